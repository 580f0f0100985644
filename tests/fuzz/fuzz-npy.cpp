// .npy bytes: the header, the dtype and the shape against the data (engine/formats/npy.h).
#include "engine/formats/npy.h"
#include "tests/fuzz/fuzz-target.h"

static void run(const std::string & input) {
    const mdmp::npy_raw a = mdmp::decode_npy(input, "fuzz.npy");
    (void) mdmp::npy_to_f32(a, "fuzz.npy");
}

MDMP_FUZZ_TARGET(run)
