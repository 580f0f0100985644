// The default model and the text-encoder vocabulary, compiled into mdmp so it runs without files.
#pragma once
#include "engine/network/model.h"
#include "engine/prediction/text-encoder.h"

#include <cstdint>
#include <span>
#include <string>

namespace mdmp {

// The name that stands for the built-in model (`--model builtin`, or no --model at all).
inline constexpr const char * builtin_model_name = "builtin";

bool have_builtin_model();
// The built-in model's safetensors bytes (empty without one): what caches of its outputs are keyed by.
std::span<const uint8_t> builtin_model_bytes();
// `path` empty or "builtin": the built-in model; otherwise the file. Throws naming what is missing.
mdmp_model load_model_or_builtin(const std::string & path);
// $MDMP_ASSETS/text/glove-100d.vocab when MDMP_ASSETS is set, else the built-in vocabulary.
glove_encoder load_text_encoder();

} // namespace mdmp
