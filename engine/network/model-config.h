// MDMP hyperparameters as stored in a model file's "mdmp.config" metadata (docs/model-format.md).
#pragma once
#include "engine/core/frame-rate.h"

#include <string>

namespace mdmp {

enum class activation_kind { gelu, relu };
enum class noise_schedule_kind { cosine, linear };

// hml_vec widths: HumanML3D's 22 joints (humanml::n_feats; engine/motion is not a dependency here) and KIT's 21.
inline constexpr int hml_vec_feats = 263, hml_vec_feats_kit = 251;

struct model_config {
    std::string arch = "mdmp";
    std::string representation = "hml_vec"; // "hml_vec" or "xyz"
    int n_feats = hml_vec_feats;             // F
    int n_frames = 196;                      // N
    int latent_dim = 512;                    // D
    int num_layers = 8;
    int num_heads = 4;
    int ff_size = 1024;
    activation_kind activation = activation_kind::gelu;
    bool learned_variance = false;
    bool use_gcn = true;
    bool text_cond = true;                   // cond_mode == "text"
    int text_embed_dim = 512;                // E
    std::string text_encoder = "clip-vit-b32";
    bool text_always_masked = true;          // upstream quirk: only embed_text.bias reaches the network
    float cond_mask_prob = 0.1f;
    int prefix_frames = 50;
    int diffusion_steps = 50;
    noise_schedule_kind noise_schedule = noise_schedule_kind::cosine;
    float guidance = 2.5f;
    float fps = float(default_fps);
    float layer_norm_eps = 1e-5f;
    std::string name;
    std::string source;

    int head_dim() const { return latent_dim / num_heads; }
    int out_feats() const { return learned_variance ? 2 * n_feats : n_feats; }
    int seq_len() const { return n_frames + 1; }
    // True when the conditional and unconditional passes differ, so guidance needs two passes.
    bool guidance_active(float scale) const { return text_cond && !text_always_masked && scale != 1.0f; }
};

// Parses the JSON text of "mdmp.config"; `where` names the file in errors. Validates consistency.
model_config parse_model_config(const std::string & json_text, const std::string & where);
std::string model_config_to_json(const model_config & c);
void validate(const model_config & c, const std::string & where);

} // namespace mdmp
