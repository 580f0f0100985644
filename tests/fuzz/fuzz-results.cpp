// Results files (engine/prediction/results.h): the archive, then every array's shape and values.
#include "engine/formats/npz.h"
#include "engine/prediction/results.h"
#include "tests/fuzz/fuzz-target.h"

static void run(const std::string & input) {
    const mdmp::npz_file z = mdmp::npz_file::from_bytes(input, "fuzz.npz");
    (void) mdmp::read_results(z);
}

MDMP_FUZZ_TARGET(run)
