#include "engine/prediction/text-encoder.h"

#include "engine/core/error.h"

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <unordered_set>

namespace mdmp {

glove_encoder glove_encoder::load(const std::string & path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) fail("%s: cannot open the text-encoder vocabulary", path.c_str());
    const std::string b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    return parse(b, path);
}

glove_encoder glove_encoder::parse(std::string_view b, const std::string & path) {
    if (b.size() < 16 || b.compare(0, 8, "MDMPGLV1") != 0) fail("%s: not an MDMP GloVe vocabulary (bad magic)", path.c_str());
    uint32_t n = 0, dim = 0;
    std::memcpy(&n, b.data() + 8, 4);
    std::memcpy(&dim, b.data() + 12, 4);
    if (n == 0 || dim == 0 || dim > 4096) fail("%s: implausible vocabulary header (%u words x %u)", path.c_str(), n, dim);
    glove_encoder e;
    e.dim = int(dim);
    size_t at = 16;
    for (uint32_t i = 0; i < n; ++i) {
        if (at >= b.size()) fail("%s: truncated word list (word %u of %u)", path.c_str(), i, n);
        const size_t len = uint8_t(b[at]);
        if (at + 1 + len > b.size()) fail("%s: truncated word list (word %u of %u)", path.c_str(), i, n);
        e.index.emplace(std::string(b.substr(at + 1, len)), int(i));
        at += 1 + len;
    }
    const size_t need = size_t(n) * 4 + size_t(n) * dim;
    if (b.size() - at != need) fail("%s: %zu bytes of vectors, expected %zu", path.c_str(), b.size() - at, need);
    e.scale.resize(n);
    std::memcpy(e.scale.data(), b.data() + at, size_t(n) * 4);
    e.q.resize(size_t(n) * dim);
    std::memcpy(e.q.data(), b.data() + at + size_t(n) * 4, e.q.size());
    return e;
}

std::string glove_encoder::default_path() {
    if (const char * d = std::getenv("MDMP_ASSETS")) return std::string(d) + "/text/glove-100d.vocab";
    return std::string(MDMP_SOURCE_ASSETS) + "/text/glove-100d.vocab";
}

std::vector<std::string> glove_encoder::tokenize(const std::string & text) {
    const auto upper = [](char c) { return c >= 'A' && c <= 'Z'; };
    const auto lower = [](char c) { return c >= 'a' && c <= 'z'; };
    std::vector<std::string> out;
    std::string cur;
    for (size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (!upper(c) && !lower(c)) {
            if (!cur.empty()) out.push_back(std::move(cur)), cur.clear();
            continue;
        }
        // A capital starts a new word after a lower-case letter ("JumpTwist") or ends an acronym
        // when a lower-case letter follows it ("GRSData" -> grs data): CMU labels run words together.
        if (upper(c) && !cur.empty()) {  // cur holds letters, so text[i - 1] is one
            const char prev = text[i - 1];
            const bool next_lower = i + 1 < text.size() && lower(text[i + 1]);
            if (lower(prev) || (upper(prev) && next_lower)) out.push_back(std::move(cur)), cur.clear();
        }
        cur += upper(c) ? char(c - 'A' + 'a') : c;
    }
    if (!cur.empty()) out.push_back(cur);
    return out;
}

std::vector<float> glove_encoder::encode(const std::string & text, std::vector<std::string> * known) const {
    static const std::unordered_set<std::string> stop = {"a",  "an", "the", "of", "to",  "and", "in",   "on",   "at",    "with", "is",  "are", "was",
                                                         "were", "be", "been", "s", "it", "its", "his", "her", "their", "this", "that", "as",  "by"};
    std::vector<double> acc(size_t(dim), 0.0);
    int n = 0;
    if (known) known->clear();
    for (const std::string & w : tokenize(text)) {
        if (stop.count(w)) continue;
        auto it = index.find(w);
        if (it == index.end()) continue;
        const size_t i = size_t(it->second);
        for (int k = 0; k < dim; ++k) acc[size_t(k)] += double(scale[i]) * q[i * size_t(dim) + size_t(k)];
        ++n;
        if (known) known->push_back(w);
    }
    std::vector<float> out(size_t(dim), 0.0f);
    if (n)
        for (int k = 0; k < dim; ++k) out[size_t(k)] = float(acc[size_t(k)] / n);
    return out;
}

} // namespace mdmp
