#include "engine/prediction/builtin-assets.h"

#include "engine/core/error.h"

#include <cstdint>
#include <cstdlib>
#include <span>
#include <string_view>

extern "C" {
extern const uint8_t mdmp_builtin_model_begin[], mdmp_builtin_model_end[];
extern const uint8_t mdmp_builtin_vocab_begin[], mdmp_builtin_vocab_end[];
}

namespace mdmp {

namespace {
std::span<const uint8_t> between(const uint8_t * b, const uint8_t * e) { return {b, size_t(e - b)}; }
} // namespace

std::span<const uint8_t> builtin_model_bytes() { return between(mdmp_builtin_model_begin, mdmp_builtin_model_end); }

bool have_builtin_model() { return !between(mdmp_builtin_model_begin, mdmp_builtin_model_end).empty(); }

mdmp_model load_model_or_builtin(const std::string & path) {
    if (!path.empty() && path != builtin_model_name) return load_model(path);
    if (!have_builtin_model()) fail("this build of mdmp has no built-in model (assets/models/ was empty when it was built): give a model file");
    return load_model(between(mdmp_builtin_model_begin, mdmp_builtin_model_end), builtin_model_name);
}

glove_encoder load_text_encoder() {
    if (std::getenv("MDMP_ASSETS")) return glove_encoder::load(glove_encoder::default_path());
    const std::span<const uint8_t> v = between(mdmp_builtin_vocab_begin, mdmp_builtin_vocab_end);
    const std::string_view bytes(reinterpret_cast<const char *>(v.data()), v.size());
    return glove_encoder::parse(bytes, "built-in text vocabulary");
}

} // namespace mdmp
