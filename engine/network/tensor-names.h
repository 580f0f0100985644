// Checkpoint key names (upstream MDMP state_dict keys). The loader never spells a key inline.
#pragma once
#include <string>

namespace mdmp::names {

inline const char * input_weight = "input_process.poseEmbedding.weight";
inline const char * input_att = "input_process.poseEmbedding.att";
inline const char * input_bias = "input_process.poseEmbedding.bias";
inline const char * pos_table = "sequence_pos_encoder.pe";
inline const char * pos_table_copy = "embed_timestep.sequence_pos_encoder.pe";
inline const char * time_w0 = "embed_timestep.time_embed.0.weight";
inline const char * time_b0 = "embed_timestep.time_embed.0.bias";
inline const char * time_w2 = "embed_timestep.time_embed.2.weight";
inline const char * time_b2 = "embed_timestep.time_embed.2.bias";
inline const char * text_w = "embed_text.weight";
inline const char * text_b = "embed_text.bias";
inline const char * output_weight = "output_process.poseFinal.weight";
inline const char * output_att = "output_process.poseFinal.att";
inline const char * output_bias = "output_process.poseFinal.bias";
inline const char * norm_mean = "normalization.mean";
inline const char * norm_std = "normalization.std";

// seqTransEncoder.layers.{l}.<suffix>
inline const char * layer_qkv_w = "self_attn.in_proj_weight";
inline const char * layer_qkv_b = "self_attn.in_proj_bias";
inline const char * layer_out_w = "self_attn.out_proj.weight";
inline const char * layer_out_b = "self_attn.out_proj.bias";
inline const char * layer_ff1_w = "linear1.weight";
inline const char * layer_ff1_b = "linear1.bias";
inline const char * layer_ff2_w = "linear2.weight";
inline const char * layer_ff2_b = "linear2.bias";
inline const char * layer_ln1_w = "norm1.weight";
inline const char * layer_ln1_b = "norm1.bias";
inline const char * layer_ln2_w = "norm2.weight";
inline const char * layer_ln2_b = "norm2.bias";

inline std::string layer(int l, const char * suffix) { return "seqTransEncoder.layers." + std::to_string(l) + "." + suffix; }

} // namespace mdmp::names
