#include "engine/evaluation/dataset.h"

#include "engine/core/error.h"
#include "engine/formats/npy.h"
#include "engine/formats/npz.h"
#include "engine/formats/safetensors.h"

#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace mdmp {

namespace fs = std::filesystem;

static std::string slurp(const std::string & path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) fail("%s: cannot open", path.c_str());
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

std::vector<caption> parse_captions(const std::string & text, const std::string & where) {
    std::vector<caption> out;
    std::istringstream in(text);
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
        ++n;
        while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
        if (line.empty()) continue;
        std::vector<std::string> f;
        size_t b = 0;
        for (size_t e; (e = line.find('#', b)) != std::string::npos; b = e + 1) f.push_back(line.substr(b, e - b));
        f.push_back(line.substr(b));
        if (f.size() != 4) fail("%s:%d: expected 'caption#tokens#from#to', found %zu fields", where.c_str(), n, f.size());
        caption c;
        c.text = f[0];
        std::istringstream toks(f[1]);
        for (std::string t; toks >> t;) c.tokens.push_back(t);
        auto num = [&](const std::string & s) {
            char * end = nullptr;
            const double v = std::strtod(s.c_str(), &end);
            if (s.empty() || *end || std::isinf(v)) fail("%s:%d: '%s' is not a time in seconds", where.c_str(), n, s.c_str());
            return float(std::isnan(v) ? 0 : v); // HumanML3D writes nan for "whole clip" in a few files
        };
        c.from = num(f[2]);
        c.to = num(f[3]);
        out.push_back(std::move(c));
    }
    return out;
}

humanml3d_folder::humanml3d_folder(const std::string & dir) : dir_(dir) {
    if (!fs::is_directory(dir)) fail("%s: not a folder", dir.c_str());
    for (const char * sub : {"new_joint_vecs", "texts"})
        if (!fs::is_directory(fs::path(dir) / sub)) fail("%s: not a HumanML3D folder (no %s/)", dir.c_str(), sub);
    for (auto [file, dst] : {std::pair{"Mean.npy", &mean_}, std::pair{"Std.npy", &std_}}) {
        const std::string p = (fs::path(dir) / file).string();
        if (!fs::exists(p)) continue;
        npy_array a = read_npy(p);
        if (a.numel() != 263) fail("%s: expected 263 values, got %lld", p.c_str(), (long long) a.numel());
        *dst = std::move(a.data);
    }
}

std::vector<std::string> humanml3d_folder::split(const std::string & name) const {
    const fs::path p = fs::path(dir_) / (name + ".txt");
    std::vector<std::string> out;
    if (!fs::exists(p)) return out;
    std::istringstream in(slurp(p.string()));
    for (std::string line; std::getline(in, line);) {
        while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
        if (!line.empty()) out.push_back(line);
    }
    return out;
}

std::vector<float> humanml3d_folder::features(const std::string & name, int & frames) const {
    const std::string p = (fs::path(dir_) / "new_joint_vecs" / (name + ".npy")).string();
    npy_array a = read_npy(p);
    if (a.shape.size() != 2 || a.shape[1] != 263) fail("%s: shape %s, expected [T, 263]", p.c_str(), shape_str(a.shape).c_str());
    frames = int(a.shape[0]);
    return std::move(a.data);
}

std::vector<float> humanml3d_folder::joints(const std::string & name, int & frames) const {
    const std::string p = (fs::path(dir_) / "new_joints" / (name + ".npy")).string();
    npy_array a = read_npy(p);
    if (a.shape.size() != 3 || a.shape[1] != 22 || a.shape[2] != 3) fail("%s: shape %s, expected [T, 22, 3]", p.c_str(), shape_str(a.shape).c_str());
    frames = int(a.shape[0]);
    return std::move(a.data);
}

std::vector<caption> humanml3d_folder::captions(const std::string & name) const {
    const std::string p = (fs::path(dir_) / "texts" / (name + ".txt")).string();
    return parse_captions(slurp(p), p);
}

cmu22_corpus::cmu22_corpus(const std::string & dir) {
    const std::string npz = (fs::path(dir) / "cmu22.npz").string(), idx = (fs::path(dir) / "index.json").string();
    npz_file z(npz);
    const npy_raw & pos = z.raw("positions_mm");
    if (pos.descr != "<i2" || pos.shape.size() != 3 || pos.shape[1] != 22 || pos.shape[2] != 3)
        fail("%s: positions_mm is %s %s, expected int16 [N, 22, 3]", npz.c_str(), pos.descr.c_str(), shape_str(pos.shape).c_str());
    mm_.resize(pos.bytes.size() / 2);
    std::memcpy(mm_.data(), pos.bytes.data(), pos.bytes.size());
    const npy_raw & off = z.raw("clip_offsets");
    if (off.descr != "<i8" || off.shape.size() != 1) fail("%s: clip_offsets should be int64 [n + 1]", npz.c_str());
    std::vector<int64_t> offsets(size_t(off.shape[0]));
    std::memcpy(offsets.data(), off.bytes.data(), off.bytes.size());
    fps_ = int(z.i64("fps"));
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(slurp(idx));
    } catch (const nlohmann::json::exception & e) {
        fail("%s: not valid JSON: %s", idx.c_str(), e.what());
    }
    if (!j.is_array() || j.size() + 1 != offsets.size()) fail("%s: %zu entries for %zu clips in %s", idx.c_str(), j.size(), offsets.size() - 1, npz.c_str());
    const int64_t total = int64_t(mm_.size() / 66);
    for (size_t k = 0; k < j.size(); ++k) {
        corpus_clip c;
        c.id = j[k].value("id", "");
        c.text = j[k].value("text", "");
        c.split = j[k].value("split", "");
        c.subject = j[k].value("subject", 0);
        c.trial = j[k].value("trial", 0);
        c.offset = offsets[k];
        c.frames = int(offsets[k + 1] - offsets[k]);
        if (c.frames < 1 || offsets[k + 1] > total || c.frames != j[k].value("frames", c.frames))
            fail("%s: clip %zu (%s): offsets disagree with the archive", idx.c_str(), k, c.id.c_str());
        clips_.push_back(std::move(c));
    }
}

int cmu22_corpus::find(const std::string & id) const {
    for (size_t i = 0; i < clips_.size(); ++i)
        if (clips_[i].id == id) return int(i);
    return -1;
}

std::vector<float> cmu22_corpus::positions(int k) const {
    if (k < 0 || k >= int(clips_.size())) fail("cmu22: clip %d outside [0, %zu)", k, clips_.size());
    const corpus_clip & c = clips_[size_t(k)];
    std::vector<float> out(size_t(c.frames) * 66);
    for (size_t i = 0; i < out.size(); ++i) out[i] = float(mm_[size_t(c.offset) * 66 + i]) / 1000.0f;
    return out;
}

std::vector<int> cmu22_corpus::windows(int k, int length, int stride) const {
    if (length < 1 || stride < 1) fail("cmu22: window length and stride must be >= 1");
    std::vector<int> starts;
    const int T = clips_.at(size_t(k)).frames;
    for (int s = 0; s + length <= T; s += stride) starts.push_back(s);
    return starts;
}

} // namespace mdmp
