// .npz archives, stored and deflated members (engine/formats/npz.h), and every accessor on them.
#include "engine/formats/npz.h"
#include "tests/fuzz/fuzz-target.h"

static void run(const std::string & input) {
    const mdmp::npz_file z = mdmp::npz_file::from_bytes(input, "fuzz.npz");
    for (const std::string & name : z.names()) {
        const mdmp::npy_raw & r = z.raw(name);
        try {
            (void) z.f32(name);
        } catch (const mdmp::error &) {
        }
        if (r.numel() != 1) continue;
        try {
            (void) z.i64(name);
            (void) z.scalar(name);
        } catch (const mdmp::error &) {
        }
        try {
            (void) z.string(name);
        } catch (const mdmp::error &) {
        }
    }
}

MDMP_FUZZ_TARGET(run)
