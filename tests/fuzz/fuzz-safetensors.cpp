// safetensors bytes (engine/formats/safetensors.h), then the model file on top of them: the
// mdmp.config metadata and every weight by name and shape (engine/network/model.h).
#include "engine/formats/safetensors.h"
#include "engine/network/model.h"
#include "tests/fuzz/fuzz-target.h"

#include <span>

static void run(const std::string & input) {
    const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t *>(input.data()), input.size());
    {
        const mdmp::safetensors_file f(bytes, "fuzz.safetensors");
        for (const auto & [name, t] : f.tensors()) {
            try {
                if (t.type == mdmp::dtype::f32) (void) f.f32(name);
                else if (t.type == mdmp::dtype::f64) (void) f.f64(name);
                else (void) f.i64(name);
            } catch (const mdmp::error &) {
            }
        }
    }
    (void) mdmp::load_model(bytes, "fuzz.safetensors");
}

MDMP_FUZZ_TARGET(run)
