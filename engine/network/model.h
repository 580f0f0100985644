// MDMP weights: plain views into the memory-mapped model file, loaded by name with shape checks.
#pragma once
#include "engine/network/model-config.h"
#include "engine/formats/safetensors.h"
#include "engine/network/gemm-onednn.h"

#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

namespace mdmp {

using fspan = std::span<const float>;

struct mdmp_layer {
    fspan qkv_w, qkv_b;   // self_attn.in_proj_*     [3D, D], [3D]
    fspan out_w, out_b;   // self_attn.out_proj.*    [D, D], [D]
    fspan ff1_w, ff1_b;   // linear1.*               [ff, D], [ff]
    fspan ff2_w, ff2_b;   // linear2.*               [D, ff], [D]
    fspan ln1_w, ln1_b;   // norm1.*                 [D]
    fspan ln2_w, ln2_b;   // norm2.*                 [D]
};

// bf16 copies of weight matrices by tensor name, made on first use (bf16 GEMMs) in the layout the bf16
// product reads (gemm-onednn.h), and shared by every copy of the model and every forward state: the
// model's own tensors stay read-only views.
class bf16_weights {
public:
    // The weight `name` (values w, [N, K] with trans_b or [K, N]) made for products of that shape.
    const bf16_weight * get(const std::string & name, std::span<const float> w, bool trans_b, int K, int N);
    size_t bytes() const;

private:
    mutable std::mutex mu_;
    std::map<std::string, bf16_weight> by_name_;
};

struct mdmp_model {
    model_config config;
    std::string path;
    std::string config_text; // the mdmp.config JSON as stored (hashed into results files)

    fspan input_w;        // input_process.poseEmbedding.weight  GCN [F, D], linear [D, F]
    fspan input_att;      // input_process.poseEmbedding.att     [N, N] (GCN)
    fspan input_b;        // input_process.poseEmbedding.bias    [D]
    fspan pe;             // sequence_pos_encoder.pe             [L, 1, D]
    int64_t pe_rows = 0;
    fspan time_w0, time_b0, time_w2, time_b2; // embed_timestep.time_embed.{0,2}
    fspan text_w, text_b; // embed_text.*                        [D, E], [D]
    std::vector<mdmp_layer> layers;
    fspan output_w;       // output_process.poseFinal.weight     GCN [D, Fo], linear [Fo, D]
    fspan output_att;     // output_process.poseFinal.att        [N, N] (GCN)
    fspan output_b;       // output_process.poseFinal.bias       [Fo]
    fspan mean, std;      // normalization.*                     [F]

    size_t n_params = 0;  // learnable parameters (tables and normalisation excluded)

    std::shared_ptr<const safetensors_file> file; // keeps the mapping alive
    std::shared_ptr<bf16_weights> bf16 = std::make_shared<bf16_weights>();
};

// Loads and checks a model file; throws mdmp::error naming the file and the tensor or field.
mdmp_model load_model(const std::string & path);
// From safetensors bytes the caller keeps alive (a model compiled into the binary); `name` is its path in messages.
mdmp_model load_model(std::span<const uint8_t> bytes, const std::string & name);

} // namespace mdmp
