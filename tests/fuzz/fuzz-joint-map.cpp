// Joint map JSON (engine/motion/retarget.h, docs/motion-formats.md).
#include "engine/motion/retarget.h"
#include "tests/fuzz/fuzz-target.h"

static void run(const std::string & input) { (void) mdmp::parse_joint_map(input, "fuzz.json"); }

MDMP_FUZZ_TARGET(run)
