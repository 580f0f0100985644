// The model config, the JSON text of a model file's "mdmp.config" metadata (engine/network/model-config.h).
#include "engine/network/model-config.h"
#include "tests/fuzz/fuzz-target.h"

static void run(const std::string & input) { (void) mdmp::parse_model_config(input, "fuzz.safetensors"); }

MDMP_FUZZ_TARGET(run)
