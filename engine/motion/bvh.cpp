#include "engine/motion/bvh.h"

#include "engine/core/atomic-file.h"
#include "engine/core/error.h"
#include "engine/core/option-table.h"
#include "engine/core/size-limits.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string_view>
#include <unistd.h>

namespace mdmp {

int bvh_motion::find(const std::string & name) const {
    for (size_t i = 0; i < joints.size(); ++i)
        if (joints[i].name == name) return int(i);
    return -1;
}

namespace {

struct tokenizer {
    const std::string & s;
    const std::string & where;
    size_t pos = 0;
    int line = 1;

    bool skip_space() {
        while (pos < s.size() && (s[pos] == ' ' || s[pos] == '\t' || s[pos] == '\r' || s[pos] == '\n')) {
            if (s[pos] == '\n') ++line;
            ++pos;
        }
        return pos < s.size();
    }
    // The next token as a view into the text (the motion data is read without a copy per number).
    std::string_view next_view() {
        if (!skip_space()) return {};
        const size_t b = pos;
        while (pos < s.size() && !std::isspace(uint8_t(s[pos]))) ++pos;
        return std::string_view(s).substr(b, pos - b);
    }
    std::string next() { return std::string(next_view()); }
    std::string expect_any(const char * what) {
        std::string t = next();
        if (t.empty()) fail("%s:%d: unexpected end of file, expected %s", where.c_str(), line, what);
        return t;
    }
    void expect(const char * word) {
        std::string t = next();
        if (t != word) fail("%s:%d: expected '%s', found '%s'", where.c_str(), line, word, t.empty() ? "end of file" : t.c_str());
    }
    double number(const char * what) {
        std::string t = next();
        if (t.empty()) fail("%s:%d: unexpected end of file, expected %s", where.c_str(), line, what);
        const auto v = to_number(t);
        if (!v) fail("%s:%d: expected %s, found '%s'", where.c_str(), line, what, t.c_str());
        return *v;
    }
    std::string rest_of_line() {
        while (pos < s.size() && (s[pos] == ' ' || s[pos] == '\t')) ++pos;
        const size_t b = pos;
        while (pos < s.size() && s[pos] != '\n') ++pos;
        std::string r = s.substr(b, pos - b);
        while (!r.empty() && (r.back() == '\r' || r.back() == ' ' || r.back() == '\t')) r.pop_back();
        return r;
    }
};

void parse_joint(tokenizer & tk, bvh_motion & m, int parent, bool end_site, std::string name, int depth) {
    if (depth > limits::max_bvh_depth) fail("%s:%d: the hierarchy nests deeper than %d joints", tk.where.c_str(), tk.line, limits::max_bvh_depth);
    if (int(m.joints.size()) >= limits::max_bvh_joints) fail("%s:%d: the hierarchy has more than %d joints", tk.where.c_str(), tk.line, limits::max_bvh_joints);
    bvh_joint j;
    j.name = std::move(name);
    j.parent = parent;
    j.end_site = end_site;
    const int index = int(m.joints.size());
    m.joints.push_back(j);
    tk.expect("{");
    for (;;) {
        const std::string t = tk.expect_any("OFFSET, CHANNELS, JOINT, End or }");
        if (t == "}") return;
        if (t == "OFFSET") {
            for (int c = 0; c < 3; ++c) m.joints[size_t(index)].offset[size_t(c)] = tk.number("an OFFSET value");
        } else if (t == "CHANNELS") {
            if (end_site) fail("%s:%d: an End Site cannot have channels", tk.where.c_str(), tk.line);
            const double n = tk.number("a channel count");
            if (n < 0 || n > 6 || n != std::floor(n)) fail("%s:%d: channel count %g is not 0..6", tk.where.c_str(), tk.line, n);
            m.joints[size_t(index)].first_channel = m.channels;
            for (int c = 0; c < int(n); ++c) {
                const std::string ch = tk.expect_any("a channel name");
                bvh_channel k;
                if (ch == "Xposition") k = bvh_channel::x_position;
                else if (ch == "Yposition") k = bvh_channel::y_position;
                else if (ch == "Zposition") k = bvh_channel::z_position;
                else if (ch == "Xrotation") k = bvh_channel::x_rotation;
                else if (ch == "Yrotation") k = bvh_channel::y_rotation;
                else if (ch == "Zrotation") k = bvh_channel::z_rotation;
                else fail("%s:%d: unknown channel '%s'", tk.where.c_str(), tk.line, ch.c_str());
                m.joints[size_t(index)].channels.push_back(k);
                ++m.channels;
            }
        } else if (t == "JOINT") {
            if (end_site) fail("%s:%d: an End Site cannot have children", tk.where.c_str(), tk.line);
            std::string child = tk.rest_of_line();
            if (child.empty()) fail("%s:%d: JOINT without a name", tk.where.c_str(), tk.line);
            parse_joint(tk, m, index, false, child, depth + 1);
        } else if (t == "End") {
            tk.expect("Site");
            parse_joint(tk, m, index, true, m.joints[size_t(index)].name + "_end", depth + 1);
        } else {
            fail("%s:%d: unexpected '%s' in the hierarchy", tk.where.c_str(), tk.line, t.c_str());
        }
    }
}

} // namespace

bvh_motion parse_bvh(const std::string & text, const std::string & where) {
    tokenizer tk{text, where};
    bvh_motion m;
    tk.expect("HIERARCHY");
    tk.expect("ROOT");
    std::string root = tk.rest_of_line();
    if (root.empty()) fail("%s:%d: ROOT without a name", where.c_str(), tk.line);
    parse_joint(tk, m, -1, false, root, 0);
    tk.expect("MOTION");
    tk.expect("Frames:");
    const double declared = tk.number("the frame count");
    if (declared < 0 || declared != std::floor(declared)) fail("%s:%d: bad frame count %g", where.c_str(), tk.line, declared);
    if (declared > double(limits::max_bvh_frames)) fail("%s:%d: Frames: %g is more than %lld", where.c_str(), tk.line, declared, (long long) limits::max_bvh_frames);
    tk.expect("Frame");
    tk.expect("Time:");
    m.frame_time = tk.number("the frame time");
    if (!(m.frame_time > 0) || m.frame_time > 60) fail("%s:%d: Frame Time: %g s is not in (0, 60]", where.c_str(), tk.line, m.frame_time);
    if (m.frame_time < 1e-6) fail("%s:%d: Frame Time: %g s is below a microsecond", where.c_str(), tk.line, m.frame_time);
    // Data rows: read every number; tolerate a header count one off from the rows present.
    std::vector<double> & v = m.values;
    // Reserved as declared, but never more than the text can hold (a number and a separator: 2 bytes).
    v.reserve(std::min(size_t(declared + 1) * size_t(m.channels), text.size() / 2 + 1));
    while (tk.skip_space()) {
        const int line = tk.line;
        const std::string_view t = tk.next_view();
        const auto x = to_number(t);
        if (!x) fail("%s:%d: expected a number in the motion data, found '%s'", where.c_str(), line, std::string(t).c_str());
        v.push_back(*x);
    }
    if (m.channels == 0) fail("%s: the hierarchy has no channels", where.c_str());
    const size_t rows = v.size() / size_t(m.channels);
    if (v.size() % size_t(m.channels) != 0)
        fail("%s:%d: the motion data ends inside a frame (%zu values, %d per frame)", where.c_str(), tk.line, v.size(), m.channels);
    const long long d = (long long) declared;
    if ((long long) rows == d + 1 || (long long) rows == d - 1) {
        m.warning = format("%s: header says %lld frames, the file has %zu; using %zu", where.c_str(), d, rows, rows);
    } else if ((long long) rows != d) {
        fail("%s: header says %lld frames but the file has %zu", where.c_str(), d, rows);
    }
    m.frames = int(rows);
    if (m.frames < 1) fail("%s: no motion frames", where.c_str());
    // Positions are computed for every joint and frame: bounded before any caller allocates them, also
    // by the data present (joints without channels cost the file a few bytes each).
    const int64_t max_joint_frames = std::min<int64_t>(limits::max_bvh_joint_frames, 16 * int64_t(v.size()) + 65536);
    if (int64_t(rows) * int64_t(m.joints.size()) > max_joint_frames)
        fail("%s: %zu frames of %zu joints are more than %lld joint-frames (at most 16 per value of motion data)", where.c_str(), rows, m.joints.size(),
             (long long) max_joint_frames);
    return m;
}

bvh_motion read_bvh(const std::string & path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) fail("%s: cannot open", path.c_str());
    std::stringstream ss;
    ss << f.rdbuf();
    return parse_bvh(ss.str(), path);
}

namespace {

using m3 = std::array<std::array<double, 3>, 3>;

m3 axis_rotation(int axis, double deg) {
    const double a = deg * std::numbers::pi / 180.0, c = std::cos(a), s = std::sin(a);
    if (axis == 0) return {{{1, 0, 0}, {0, c, -s}, {0, s, c}}};
    if (axis == 1) return {{{c, 0, s}, {0, 1, 0}, {-s, 0, c}}};
    return {{{c, -s, 0}, {s, c, 0}, {0, 0, 1}}};
}

m3 mul(const m3 & a, const m3 & b) {
    m3 c{};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) c[size_t(i)][size_t(j)] = a[size_t(i)][0] * b[0][size_t(j)] + a[size_t(i)][1] * b[1][size_t(j)] + a[size_t(i)][2] * b[2][size_t(j)];
    return c;
}

} // namespace

std::vector<double> bvh_positions(const bvh_motion & m) {
    const size_t J = m.joints.size();
    std::vector<double> out(size_t(m.frames) * J * 3);
    std::vector<m3> R(J);
    for (int f = 0; f < m.frames; ++f) {
        const double * row = m.values.data() + size_t(f) * size_t(m.channels);
        double * o = out.data() + size_t(f) * J * 3;
        for (size_t j = 0; j < J; ++j) {
            const bvh_joint & b = m.joints[j];
            std::array<double, 3> t = b.offset;
            m3 local{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
            for (size_t c = 0; c < b.channels.size(); ++c) {
                const double v = row[b.first_channel + int(c)];
                switch (b.channels[c]) {
                    case bvh_channel::x_position: t[0] += v; break;
                    case bvh_channel::y_position: t[1] += v; break;
                    case bvh_channel::z_position: t[2] += v; break;
                    case bvh_channel::x_rotation: local = mul(local, axis_rotation(0, v)); break;
                    case bvh_channel::y_rotation: local = mul(local, axis_rotation(1, v)); break;
                    case bvh_channel::z_rotation: local = mul(local, axis_rotation(2, v)); break;
                }
            }
            if (b.parent < 0) {
                R[j] = local;
                for (int c = 0; c < 3; ++c) o[3 * j + size_t(c)] = t[size_t(c)];
            } else {
                const m3 & P = R[size_t(b.parent)];
                for (int c = 0; c < 3; ++c)
                    o[3 * j + size_t(c)] = o[3 * size_t(b.parent) + size_t(c)] + P[size_t(c)][0] * t[0] + P[size_t(c)][1] * t[1] + P[size_t(c)][2] * t[2];
                R[j] = mul(P, local);
            }
        }
    }
    return out;
}

std::string format_bvh(const bvh_motion & m) {
    std::string s = "HIERARCHY\n";
    auto ind = [](int d) { return std::string(size_t(d) * 2, ' '); };
    std::vector<int> depth(m.joints.size(), 0);
    static const char * names[] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};
    for (size_t j = 0; j < m.joints.size(); ++j) {
        const bvh_joint & b = m.joints[j];
        depth[j] = b.parent < 0 ? 0 : depth[size_t(b.parent)] + 1;
        // Close the blocks of the previous joints that are not ancestors of this one.
        if (j > 0) {
            int d = depth[j - 1];
            while (d >= depth[j]) s += ind(d--) + "}\n";
        }
        const int d = depth[j];
        if (b.end_site) s += ind(d) + "End Site\n";
        else s += ind(d) + (b.parent < 0 ? "ROOT " : "JOINT ") + b.name + "\n";
        s += ind(d) + "{\n";
        s += ind(d + 1) + format("OFFSET %.6f %.6f %.6f\n", b.offset[0], b.offset[1], b.offset[2]);
        if (!b.end_site) {
            s += ind(d + 1) + "CHANNELS " + std::to_string(b.channels.size());
            for (auto c : b.channels) s += std::string(" ") + names[int(c)];
            s += "\n";
        }
    }
    for (int d = m.joints.empty() ? -1 : depth.back(); d >= 0; --d) s += ind(d) + "}\n";
    s += "MOTION\nFrames: " + std::to_string(m.frames) + "\n" + format("Frame Time: %.8f\n", m.frame_time);
    for (int f = 0; f < m.frames; ++f) {
        for (int c = 0; c < m.channels; ++c) s += format(c ? " %.6f" : "%.6f", m.values[size_t(f) * size_t(m.channels) + size_t(c)]);
        s += "\n";
    }
    return s;
}

void write_bvh(const std::string & path, const bvh_motion & m) { write_file_atomically(path, format_bvh(m)); }

} // namespace mdmp
