#include "engine/evaluation/item-record.h"

#include "engine/core/error.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

namespace mdmp {

namespace {

std::string quote(const std::string & s) {
    if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
}

// Splits one CSV record starting at `pos` (quoted fields may hold newlines); advances `pos`.
std::vector<std::string> split_record(const std::string & t, size_t & pos) {
    std::vector<std::string> f(1);
    bool q = false;
    for (; pos < t.size(); ++pos) {
        const char c = t[pos];
        if (q) {
            if (c == '"' && pos + 1 < t.size() && t[pos + 1] == '"') f.back() += '"', ++pos;
            else if (c == '"') q = false;
            else f.back() += c;
        } else if (c == '"') {
            q = true;
        } else if (c == ',') {
            f.emplace_back();
        } else if (c == '\n') {
            ++pos;
            break;
        } else if (c != '\r') {
            f.back() += c;
        }
    }
    return f;
}

} // namespace

double item_record::get(const std::string & name) const {
    for (const auto & [k, v] : values)
        if (k == name) return v;
    return std::numeric_limits<double>::quiet_NaN();
}

std::string encode_records_csv(const std::vector<item_record> & rows) {
    const item_record * proto = nullptr;
    for (const auto & r : rows)
        if (r.ok()) { proto = &r; break; }
    std::string out = "item,id,text,status";
    if (proto)
        for (const auto & [k, v] : proto->values) out += "," + k;
    out += "\n";
    char buf[64];
    for (const auto & r : rows) {
        out += std::to_string(r.index) + "," + quote(r.id) + "," + quote(r.text) + "," + quote(r.status);
        if (proto)
            for (const auto & [k, v0] : proto->values) {
                const double v = r.get(k);
                out += ",";
                if (std::isfinite(v)) {
                    std::snprintf(buf, sizeof buf, "%.17g", v); // exact: a resumed run aggregates the same numbers
                    out += buf;
                } else if (std::isinf(v)) {
                    out += v > 0 ? "inf" : "-inf";
                }
            }
        out += "\n";
    }
    return out;
}

std::vector<item_record> read_records_csv(const std::string & path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) fail("%s: cannot open", path.c_str());
    std::stringstream ss;
    ss << f.rdbuf();
    const std::string t = ss.str();
    size_t pos = 0;
    const std::vector<std::string> head = split_record(t, pos);
    if (head.size() < 4 || head[0] != "item" || head[1] != "id" || head[2] != "text" || head[3] != "status")
        fail("%s:1: expected the header item,id,text,status,...", path.c_str());
    std::vector<item_record> rows;
    for (int line = 2; pos < t.size(); ++line) {
        const std::vector<std::string> c = split_record(t, pos);
        if (c.size() == 1 && c[0].empty()) continue;
        if (c.size() != head.size()) fail("%s:%d: %zu fields, the header has %zu", path.c_str(), line, c.size(), head.size());
        item_record r;
        char * end = nullptr;
        r.index = size_t(std::strtoull(c[0].c_str(), &end, 10));
        if (c[0].empty() || *end) fail("%s:%d: item '%s' is not an index", path.c_str(), line, c[0].c_str());
        r.id = c[1];
        r.text = c[2];
        r.status = c[3];
        for (size_t i = 4; i < c.size(); ++i) {
            double v = std::numeric_limits<double>::quiet_NaN();
            if (!c[i].empty()) {
                v = std::strtod(c[i].c_str(), &end);
                if (*end) fail("%s:%d: %s: '%s' is not a number", path.c_str(), line, head[i].c_str(), c[i].c_str());
            }
            if (r.ok()) r.set(head[i], v);
        }
        rows.push_back(std::move(r));
    }
    return rows;
}

} // namespace mdmp
