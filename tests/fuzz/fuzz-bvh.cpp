// BVH text (engine/motion/bvh.h), then what predict does with it: forward kinematics, a built-in
// joint map when one fits, metres and resampling to 20 fps (engine/motion/retarget.h).
#include "engine/motion/bvh.h"
#include "engine/motion/retarget.h"
#include "tests/fuzz/fuzz-target.h"

static void run(const std::string & input) {
    const mdmp::bvh_motion m = mdmp::parse_bvh(input, "fuzz.bvh");
    (void) mdmp::bvh_positions(m);
    const mdmp::joint_map map = mdmp::pick_joint_map(m, "fuzz.bvh");
    (void) mdmp::retarget_bvh(m, map, 20, "fuzz.bvh");
}

MDMP_FUZZ_TARGET(run)
