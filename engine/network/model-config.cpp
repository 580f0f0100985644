#include "engine/network/model-config.h"

#include "engine/core/error.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace mdmp {

using json = nlohmann::json;

template <typename T>
static T field(const json & j, const char * key, const std::string & where, bool required = true, T def = T()) {
    if (!j.contains(key)) {
        if (required) fail("%s: mdmp.config: missing field '%s'", where.c_str(), key);
        return def;
    }
    const json & v = j.at(key);
    // nlohmann converts numbers with a plain cast, undefined beyond the target's range (found by fuzz_model_config):
    // numbers are range-checked here first, and integers must be whole.
    if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
        if (!v.is_number()) fail("%s: mdmp.config: field '%s' has the wrong type (%s)", where.c_str(), key, v.dump().c_str());
        const double x = v.get<double>();
        const bool whole = std::is_floating_point_v<T> || v.is_number_integer() || x == std::floor(x);
        const bool in_range = std::isfinite(x) && x >= double(std::numeric_limits<T>::lowest()) && x <= double(std::numeric_limits<T>::max());
        if (!whole || !in_range)
            fail("%s: mdmp.config: field '%s' = %s is not %s", where.c_str(), key, v.dump().c_str(),
                 std::is_floating_point_v<T> ? "a finite number in range" : "an integer in range");
        if constexpr (std::is_integral_v<T>) {
            if (v.is_number_integer()) { // exact beyond 2^53, where the double above rounds
                if (v.is_number_unsigned() ? v.get<uint64_t>() > uint64_t(std::numeric_limits<T>::max()) : false)
                    fail("%s: mdmp.config: field '%s' = %s is not an integer in range", where.c_str(), key, v.dump().c_str());
                return T(v.get<int64_t>());
            }
        }
        return T(x);
    } else {
        try {
            return v.get<T>();
        } catch (const std::exception &) {
            fail("%s: mdmp.config: field '%s' has the wrong type (%s)", where.c_str(), key, v.dump().c_str());
        }
    }
}

model_config parse_model_config(const std::string & json_text, const std::string & where) {
    json j;
    try {
        j = json::parse(json_text);
    } catch (const std::exception & e) {
        fail("%s: mdmp.config is not valid JSON: %s", where.c_str(), e.what());
    }
    if (!j.is_object()) fail("%s: mdmp.config is not a JSON object", where.c_str());
    model_config c;
    c.arch = field<std::string>(j, "arch", where);
    c.representation = field<std::string>(j, "representation", where);
    c.n_feats = field<int>(j, "n_feats", where);
    c.n_frames = field<int>(j, "n_frames", where);
    c.latent_dim = field<int>(j, "latent_dim", where);
    c.num_layers = field<int>(j, "num_layers", where);
    c.num_heads = field<int>(j, "num_heads", where);
    c.ff_size = field<int>(j, "ff_size", where);
    const auto act = field<std::string>(j, "activation", where);
    if (act == "gelu") c.activation = activation_kind::gelu;
    else if (act == "relu") c.activation = activation_kind::relu;
    else fail("%s: mdmp.config: activation '%s' is not supported (gelu, relu)", where.c_str(), act.c_str());
    c.learned_variance = field<bool>(j, "learned_variance", where);
    c.use_gcn = field<bool>(j, "use_gcn", where);
    const auto cm = field<std::string>(j, "cond_mode", where);
    if (cm == "text") c.text_cond = true;
    else if (cm == "none") c.text_cond = false;
    else fail("%s: mdmp.config: cond_mode '%s' is not supported (text, none)", where.c_str(), cm.c_str());
    c.text_embed_dim = field<int>(j, "text_embed_dim", where, c.text_cond, 0);
    c.text_encoder = field<std::string>(j, "text_encoder", where, false, c.text_cond ? "clip-vit-b32" : "none");
    c.text_always_masked = field<bool>(j, "text_always_masked", where, c.text_cond, false);
    c.cond_mask_prob = field<float>(j, "cond_mask_prob", where, false, 0.1f);
    c.prefix_frames = field<int>(j, "prefix_frames", where);
    c.diffusion_steps = field<int>(j, "diffusion_steps", where);
    const auto ns = field<std::string>(j, "noise_schedule", where);
    if (ns == "cosine") c.noise_schedule = noise_schedule_kind::cosine;
    else if (ns == "linear") c.noise_schedule = noise_schedule_kind::linear;
    else fail("%s: mdmp.config: noise_schedule '%s' is not supported (cosine, linear)", where.c_str(), ns.c_str());
    c.guidance = field<float>(j, "guidance", where, false, 2.5f);
    c.fps = field<float>(j, "fps", where, false, float(default_fps));
    c.layer_norm_eps = field<float>(j, "layer_norm_eps", where, false, 1e-5f);
    c.name = field<std::string>(j, "name", where, false, "");
    c.source = field<std::string>(j, "source", where, false, "");
    validate(c, where);
    return c;
}

void validate(const model_config & c, const std::string & where) {
    auto bad = [&](const char * what) { fail("%s: mdmp.config: inconsistent: %s", where.c_str(), what); };
    if (c.arch != "mdmp") fail("%s: mdmp.config: arch '%s' is not 'mdmp'", where.c_str(), c.arch.c_str());
    if (c.representation != "hml_vec" && c.representation != "xyz")
        fail("%s: mdmp.config: representation '%s' is not supported (hml_vec, xyz)", where.c_str(), c.representation.c_str());
    if (c.n_feats <= 0 || c.n_frames <= 1 || c.latent_dim <= 0 || c.num_layers <= 0 || c.num_heads <= 0 || c.ff_size <= 0 || c.diffusion_steps <= 0)
        bad("sizes must be positive (n_feats, n_frames > 1, latent_dim, num_layers, num_heads, ff_size, diffusion_steps)");
    // Sane maxima: the buffers of a forward pass are sized from these before any weight is read.
    if (c.n_feats > 100000 || c.n_frames > 100000 || c.latent_dim > 65536 || c.num_layers > 1024 || c.num_heads > c.latent_dim || c.ff_size > 1048576 ||
        c.text_embed_dim > 65536)
        bad("sizes beyond the maxima (n_feats, n_frames <= 100000; latent_dim, text_embed_dim <= 65536; num_layers <= 1024; ff_size <= 1048576)");
    if (c.latent_dim % c.num_heads != 0) bad("latent_dim is not divisible by num_heads");
    if (c.representation == "hml_vec" && c.n_feats != hml_vec_feats && c.n_feats != hml_vec_feats_kit) bad("hml_vec needs n_feats 263 (22 joints) or 251 (KIT, 21 joints)");
    if (c.prefix_frames < 0 || c.prefix_frames >= c.n_frames) bad("prefix_frames must be in [0, n_frames)");
    if (c.text_cond && c.text_embed_dim <= 0) bad("cond_mode text needs text_embed_dim > 0");
    if (c.diffusion_steps > 100000) bad("diffusion_steps is implausibly large");
    if (!(c.layer_norm_eps > 0)) bad("layer_norm_eps must be > 0");
    if (!std::isfinite(c.guidance)) bad("guidance is not finite");
    if (!(c.fps > 0) || !std::isfinite(c.fps)) bad("fps must be a finite number > 0");
}

std::string model_config_to_json(const model_config & c) {
    json j = {
        {"arch", c.arch},
        {"representation", c.representation},
        {"n_feats", c.n_feats},
        {"n_frames", c.n_frames},
        {"latent_dim", c.latent_dim},
        {"num_layers", c.num_layers},
        {"num_heads", c.num_heads},
        {"ff_size", c.ff_size},
        {"activation", c.activation == activation_kind::gelu ? "gelu" : "relu"},
        {"learned_variance", c.learned_variance},
        {"use_gcn", c.use_gcn},
        {"cond_mode", c.text_cond ? "text" : "none"},
        {"text_embed_dim", c.text_embed_dim},
        {"text_encoder", c.text_encoder},
        {"text_always_masked", c.text_always_masked},
        {"cond_mask_prob", c.cond_mask_prob},
        {"prefix_frames", c.prefix_frames},
        {"diffusion_steps", c.diffusion_steps},
        {"noise_schedule", c.noise_schedule == noise_schedule_kind::cosine ? "cosine" : "linear"},
        {"guidance", c.guidance},
        {"fps", c.fps},
        {"layer_norm_eps", c.layer_norm_eps},
        {"name", c.name},
        {"source", c.source},
    };
    return j.dump();
}

} // namespace mdmp
