#include "engine/network/model.h"

#include "engine/core/error.h"
#include "engine/network/tensor-names.h"

#include <cmath>
#include <set>

namespace mdmp {

namespace {

struct loader {
    const safetensors_file & f;
    std::set<std::string> used;
    size_t n_params = 0;

    fspan get(const std::string & name, std::vector<int64_t> shape, bool param = true) {
        fspan s = f.f32(name, shape);
        for (size_t i = 0; i < s.size(); ++i)
            if (!std::isfinite(s[i])) fail("%s: tensor '%s' contains NaN or Inf at element %zu", f.path().c_str(), name.c_str(), i);
        used.insert(name);
        if (param) n_params += s.size();
        return s;
    }
};

} // namespace

namespace {

mdmp_model load_model_from(std::shared_ptr<safetensors_file> file) {
    const std::string path = file->path();
    const auto & meta = file->metadata();
    auto v = meta.find("mdmp.format_version");
    if (v == meta.end()) fail("%s: not an MDMP model file (no mdmp.format_version in __metadata__)", path.c_str());
    if (v->second != "1") fail("%s: unsupported mdmp.format_version '%s' (this build reads 1)", path.c_str(), v->second.c_str());
    auto c = meta.find("mdmp.config");
    if (c == meta.end()) fail("%s: no mdmp.config in __metadata__", path.c_str());

    mdmp_model m;
    m.path = path;
    m.config = parse_model_config(c->second, path);
    m.config_text = c->second;
    const model_config & k = m.config;
    const int64_t F = k.n_feats, N = k.n_frames, D = k.latent_dim, Fo = k.out_feats(), FF = k.ff_size;

    loader ld{*file, {}, 0};
    if (k.use_gcn) {
        m.input_w = ld.get(names::input_weight, {F, D});
        m.input_att = ld.get(names::input_att, {N, N});
    } else {
        m.input_w = ld.get(names::input_weight, {D, F});
    }
    m.input_b = ld.get(names::input_bias, {D});

    const tensor_view & pe = file->get(names::pos_table);
    if (pe.shape.size() != 3 || pe.shape[1] != 1 || pe.shape[2] != D)
        fail("%s: tensor '%s' has wrong shape; expected [L, 1, %lld], got %s", path.c_str(), names::pos_table, (long long) D, pe.shape_str().c_str());
    m.pe_rows = pe.shape[0];
    const int64_t need = std::max<int64_t>(N + 1, k.diffusion_steps);
    if (m.pe_rows < need)
        fail("%s: tensor '%s' has %lld rows; n_frames + 1 and diffusion_steps need %lld", path.c_str(), names::pos_table, (long long) m.pe_rows, (long long) need);
    m.pe = ld.get(names::pos_table, pe.shape, false);
    if (file->has(names::pos_table_copy)) ld.used.insert(names::pos_table_copy);

    m.time_w0 = ld.get(names::time_w0, {D, D});
    m.time_b0 = ld.get(names::time_b0, {D});
    m.time_w2 = ld.get(names::time_w2, {D, D});
    m.time_b2 = ld.get(names::time_b2, {D});
    if (k.text_cond) {
        m.text_w = ld.get(names::text_w, {D, k.text_embed_dim});
        m.text_b = ld.get(names::text_b, {D});
    }
    for (int l = 0; l < k.num_layers; ++l) {
        mdmp_layer L;
        L.qkv_w = ld.get(names::layer(l, names::layer_qkv_w), {3 * D, D});
        L.qkv_b = ld.get(names::layer(l, names::layer_qkv_b), {3 * D});
        L.out_w = ld.get(names::layer(l, names::layer_out_w), {D, D});
        L.out_b = ld.get(names::layer(l, names::layer_out_b), {D});
        L.ff1_w = ld.get(names::layer(l, names::layer_ff1_w), {FF, D});
        L.ff1_b = ld.get(names::layer(l, names::layer_ff1_b), {FF});
        L.ff2_w = ld.get(names::layer(l, names::layer_ff2_w), {D, FF});
        L.ff2_b = ld.get(names::layer(l, names::layer_ff2_b), {D});
        L.ln1_w = ld.get(names::layer(l, names::layer_ln1_w), {D});
        L.ln1_b = ld.get(names::layer(l, names::layer_ln1_b), {D});
        L.ln2_w = ld.get(names::layer(l, names::layer_ln2_w), {D});
        L.ln2_b = ld.get(names::layer(l, names::layer_ln2_b), {D});
        m.layers.push_back(L);
    }
    if (k.use_gcn) {
        m.output_w = ld.get(names::output_weight, {D, Fo});
        m.output_att = ld.get(names::output_att, {N, N});
    } else {
        m.output_w = ld.get(names::output_weight, {Fo, D});
    }
    m.output_b = ld.get(names::output_bias, {Fo});
    m.mean = ld.get(names::norm_mean, {F}, false);
    m.std = ld.get(names::norm_std, {F}, false);
    for (int64_t i = 0; i < F; ++i)
        if (!(m.std[size_t(i)] > 0)) fail("%s: tensor '%s': element %lld is %g, every std must be > 0", path.c_str(), names::norm_std, (long long) i, double(m.std[size_t(i)]));

    for (const auto & [name, t] : file->tensors()) {
        if (ld.used.count(name)) continue;
        if (name.rfind("seqTransEncoder.layers.", 0) == 0)
            fail("%s: unexpected tensor '%s' (config says num_layers = %d)", path.c_str(), name.c_str(), k.num_layers);
        fail("%s: unexpected tensor '%s' (not part of this MDMP configuration)", path.c_str(), name.c_str());
    }
    m.n_params = ld.n_params;
    m.file = std::move(file);
    return m;
}

} // namespace

mdmp_model load_model(const std::string & path) { return load_model_from(std::make_shared<safetensors_file>(path)); }

mdmp_model load_model(std::span<const uint8_t> bytes, const std::string & name) {
    return load_model_from(std::make_shared<safetensors_file>(bytes, name));
}

const bf16_weight * bf16_weights::get(const std::string & name, std::span<const float> w, bool trans_b, int K, int N) {
    if (w.size() != size_t(K) * size_t(N)) fail("bf16 weights: %s has %zu values, not %d x %d", name.c_str(), w.size(), K, N);
    std::lock_guard lock(mu_);
    auto it = by_name_.find(name);
    if (it == by_name_.end()) {
        it = by_name_.emplace(name, make_bf16_weight(trans_b, K, N, w.data(), trans_b ? K : N)).first;
    } else if (it->second.trans_b != trans_b || it->second.K != K || it->second.N != N) {
        fail("bf16 weights: %s was made for %d x %d, asked for %d x %d", name.c_str(), it->second.K, it->second.N, K, N);
    }
    return &it->second;
}

size_t bf16_weights::bytes() const {
    std::lock_guard lock(mu_);
    size_t n = 0;
    for (const auto & [k, v] : by_name_) n += v.data.size() * sizeof(bf16_t);
    return n;
}

} // namespace mdmp
