// Render scripts (script/script-json.h): the JSON text, batches and every field's checks. The inputs'
// files are not opened here; a batch's globs run in an empty folder.
#include "script/script-json.h"
#include "tests/fuzz/fuzz-target.h"

#include <cstdlib>
#include <string>

static void run(const std::string & input) {
    static const std::string folder = [] {
        char t[] = "/tmp/mdmp-fuzz-script-XXXXXX";
        const char * d = mkdtemp(t);
        return std::string(d ? d : "/nonexistent");
    }();
    (void) mdmp::script::read_script_text(input, folder + "/fuzz.json");
}

MDMP_FUZZ_TARGET(run)
