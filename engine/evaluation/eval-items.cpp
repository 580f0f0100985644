#include "engine/evaluation/eval-items.h"

#include "engine/core/error.h"
#include "engine/evaluation/dataset.h"
#include "engine/motion/humanml-features.h"
#include "engine/prediction/pipeline.h"

#include <algorithm>
#include <filesystem>
#include <memory>
#include <random>

namespace mdmp {

namespace fs = std::filesystem;

namespace {

// Window starts and caption choices drawn once for the whole list, so they do not depend on --shard.
struct draws {
    std::mt19937_64 rng;
    explicit draws(uint64_t seed) : rng(seed) {}
    int uniform(int n) { return n <= 1 ? 0 : int(rng() % uint64_t(n)); }
};

eval_items cmu22_items(const mdmp_model & m, const eval_data_options & o, const std::string & split) {
    if (o.corpus_dir.empty()) fail("%s: no corpus folder (give --corpus DIR or set MDMP_CMU22_DIR)", o.spec.c_str());
    auto corpus = std::make_shared<cmu22_corpus>(o.corpus_dir);
    const int N = m.config.n_frames, P = m.config.prefix_frames;
    auto clips = std::make_shared<std::vector<std::pair<int, int>>>(); // clip, window start (features)
    draws d(o.seed + 1);
    eval_items out;
    for (size_t k = 0; k < corpus->clips().size(); ++k) {
        const corpus_clip & c = corpus->clips()[k];
        if (c.split != split || c.frames - 1 < P + 10) continue;
        const int nf = c.frames - 1;
        const int start = o.windows == window_choice::random && nf > N ? d.uniform(nf - N + 1) : 0;
        clips->push_back({int(k), start});
        out.ids.push_back(c.id);
    }
    if (out.ids.empty()) fail("%s: no %s clips of at least %d frames in %s", o.spec.c_str(), split.c_str(), P + 11, o.corpus_dir.c_str());
    out.description = format("cmu22:%s (%zu clips)", split.c_str(), out.ids.size());
    out.load = [corpus, clips, N](size_t i) {
        const auto [k, start] = clips->at(i);
        const corpus_clip & c = corpus->clips()[size_t(k)];
        humanml::extracted_features e = humanml::features_from_positions(corpus->positions(k), c.frames);
        eval_item it;
        it.id = c.id;
        it.text = c.text;
        it.frames = std::min(N, e.frames - start);
        it.features.assign(e.features.begin() + ptrdiff_t(size_t(start) * 263), e.features.begin() + ptrdiff_t(size_t(start + it.frames) * 263));
        return it;
    };
    return out;
}

// Upstream's protocol (reference doc §3.1): Text2MotionDatasetV2 drops motions of fewer than 40 or 200 and
// more frames, the evaluation sorts the rest by length and takes the last items; each item gets a
// random caption, coin2 in {single, single, double}: a length of (T/4)*4 or (T/4 - 1)*4 frames, at a
// random start. Draws are made once here, in list order, so shards see the same windows.
eval_items humanml_upstream_items(const mdmp_model & m, const eval_data_options & o, std::shared_ptr<humanml3d_folder> h, const std::vector<std::string> & names,
                                  const std::string & dir, const std::string & split) {
    std::vector<std::pair<int, std::string>> by_length;
    for (const std::string & name : names) {
        int T = 0;
        h->features(name, T);
        if (T >= 40 && T < 200) by_length.push_back({T, name});
    }
    std::stable_sort(by_length.begin(), by_length.end(), [](const auto & a, const auto & b) { return a.first < b.first; });
    if (int(by_length.size()) > o.upstream_subset) by_length.erase(by_length.begin(), by_length.end() - o.upstream_subset);
    if (by_length.empty()) fail("%s: no %s motion of 40..199 frames", dir.c_str(), split.c_str());
    struct window {
        std::string name;
        int start = 0, length = 0;
        uint64_t caption = 0;
    };
    auto windows = std::make_shared<std::vector<window>>();
    draws d(o.seed + 1);
    eval_items out;
    for (const auto & [T, name] : by_length) {
        window w;
        w.name = name;
        w.caption = d.rng();
        const bool twice = d.uniform(3) == 2; // 'double' one time in three
        w.length = (T / 4 - (twice ? 1 : 0)) * 4;
        w.start = d.uniform(T - w.length + 1);
        windows->push_back(w);
        out.ids.push_back(name);
    }
    out.description = format("%s:%s, upstream protocol (%zu of %zu items)", dir.c_str(), split.c_str(), out.ids.size(), names.size());
    const int N = m.config.n_frames;
    out.load = [h, windows, N](size_t i) {
        const window & w = windows->at(i);
        int T = 0;
        const std::vector<float> f = h->features(w.name, T);
        if (w.start + w.length > T) fail("%s: %d frames, the listed window needs %d", w.name.c_str(), T, w.start + w.length);
        eval_item it;
        it.id = w.name;
        const std::vector<caption> caps = h->captions(w.name);
        if (!caps.empty()) it.text = caps[size_t(w.caption % caps.size())].text;
        it.frames = std::min(N, w.length);
        it.features.assign(f.begin() + ptrdiff_t(size_t(w.start) * 263), f.begin() + ptrdiff_t(size_t(w.start + it.frames) * 263));
        return it;
    };
    return out;
}

eval_items humanml_items(const mdmp_model & m, const eval_data_options & o, const std::string & dir, const std::string & split) {
    auto h = std::make_shared<humanml3d_folder>(dir);
    eval_items out;
    out.ids = h->split(split);
    if (out.ids.empty()) fail("%s: no %s.txt or it lists no names", dir.c_str(), split.c_str());
    if (o.windows == window_choice::upstream) return humanml_upstream_items(m, o, h, out.ids, dir, split);
    out.description = format("%s:%s (%zu items)", dir.c_str(), split.c_str(), out.ids.size());
    auto choice = std::make_shared<std::vector<uint64_t>>();
    draws d(o.seed + 1);
    for (size_t i = 0; i < out.ids.size(); ++i) choice->push_back(d.rng());
    const int N = m.config.n_frames;
    const bool random = o.windows == window_choice::random;
    auto ids = std::make_shared<std::vector<std::string>>(out.ids);
    out.load = [h, ids, choice, N, random](size_t i) {
        const std::string & name = ids->at(i);
        eval_item it;
        it.id = name;
        int T = 0;
        std::vector<float> f = h->features(name, T);
        const std::vector<caption> caps = h->captions(name);
        const uint64_t c = choice->at(i);
        if (!caps.empty()) it.text = caps[random ? size_t(c % caps.size()) : 0].text;
        const int start = random && T > N ? int((c >> 32) % uint64_t(T - N + 1)) : 0;
        it.frames = std::min(N, T - start);
        it.features.assign(f.begin() + ptrdiff_t(size_t(start) * 263), f.begin() + ptrdiff_t(size_t(start + it.frames) * 263));
        return it;
    };
    return out;
}

eval_items file_items(const mdmp_model & m, const std::vector<std::string> & files) {
    eval_items out;
    out.ids = files;
    out.description = format("%zu file%s", files.size(), files.size() == 1 ? "" : "s");
    const mdmp_model * mp = &m;
    out.load = [mp, files](size_t i) {
        input_request in;
        in.motion_path = files.at(i);
        const prepared_input p = prepare_input(*mp, in);
        eval_item it;
        it.id = files[i];
        it.frames = std::min(p.request.motion_frames, mp->config.n_frames);
        it.features.assign(p.request.motion.begin(), p.request.motion.begin() + ptrdiff_t(size_t(it.frames) * size_t(mp->config.n_feats)));
        return it;
    };
    return out;
}

} // namespace

eval_items list_eval_items(const mdmp_model & m, const eval_data_options & o) {
    const std::string & s = o.spec;
    if (s.empty()) fail("no data to evaluate (give --data)");
    if (s == "cmu22" || s.rfind("cmu22:", 0) == 0) {
        if (!o.files.empty()) fail("%s: give either a data set or files, not both", s.c_str());
        if (m.config.representation != "hml_vec") fail("%s: the model takes %s features; the corpus is evaluated through HumanML3D features", s.c_str(), m.config.representation.c_str());
        const std::string split = s.size() > 6 ? s.substr(6) : "test";
        if (o.windows == window_choice::upstream) fail("%s: --windows upstream is HumanML3D's protocol; use first or random here", s.c_str());
        return cmu22_items(m, o, split);
    }
    std::string dir = s, split = "test";
    const size_t colon = s.rfind(':');
    if (colon != std::string::npos && colon > 0 && fs::is_directory(s.substr(0, colon)) && !fs::exists(s)) dir = s.substr(0, colon), split = s.substr(colon + 1);
    if (fs::is_directory(dir)) {
        if (!o.files.empty()) fail("%s: give either a data set or files, not both", s.c_str());
        return humanml_items(m, o, dir, split);
    }
    std::vector<std::string> files{s};
    files.insert(files.end(), o.files.begin(), o.files.end());
    if (o.windows == window_choice::upstream) fail("%s: --windows upstream is HumanML3D's protocol (a folder); use first or random for files", s.c_str());
    return file_items(m, files);
}

std::vector<size_t> shard_indices(size_t n, int k, int shards) {
    if (shards < 1 || k < 0 || k >= shards) fail("shard %d/%d: expected 1 <= i <= n", k + 1, shards);
    std::vector<size_t> out;
    for (size_t i = size_t(k); i < n; i += size_t(shards)) out.push_back(i);
    return out;
}

} // namespace mdmp
