// The text encoder's two inputs (engine/prediction/text-encoder.h): the text of a prompt, encoded with
// the built-in vocabulary, and a vocabulary file (MDMP_ASSETS) when the bytes start with its magic.
#include "engine/prediction/builtin-assets.h"
#include "engine/prediction/text-encoder.h"
#include "tests/fuzz/fuzz-target.h"

static void run(const std::string & input) {
    if (input.rfind("MDMPGLV1", 0) == 0) {
        const mdmp::glove_encoder e = mdmp::glove_encoder::parse(input, "fuzz.vocab");
        (void) e.encode("a person walks forward");
        return;
    }
    static const mdmp::glove_encoder builtin = mdmp::load_text_encoder();
    std::vector<std::string> known;
    (void) builtin.encode(input, &known);
}

MDMP_FUZZ_TARGET(run)
