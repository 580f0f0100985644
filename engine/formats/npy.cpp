#include "engine/formats/npy.h"

#include "engine/core/atomic-file.h"
#include "engine/core/error.h"
#include "engine/core/size-limits.h"

#include <cstring>
#include <fstream>

namespace mdmp {

int64_t npy_array::numel() const {
    int64_t n = 1;
    for (int64_t d : shape) n *= d;
    return n;
}

static std::string header_field(const std::string & h, const std::string & key) {
    const size_t k = h.find("'" + key + "'");
    if (k == std::string::npos) return {};
    size_t c = h.find(':', k);
    if (c == std::string::npos) return {};
    ++c;
    while (c < h.size() && h[c] == ' ') ++c;
    if (c >= h.size()) return {};
    if (h[c] == '\'') {
        const size_t e = h.find('\'', c + 1);
        return e == std::string::npos ? std::string() : h.substr(c + 1, e - c - 1);
    }
    if (h[c] == '(') {
        const size_t e = h.find(')', c);
        return e == std::string::npos ? std::string() : h.substr(c, e - c + 1);
    }
    size_t e = c;
    while (e < h.size() && h[e] != ',' && h[e] != '}') ++e;
    return h.substr(c, e - c);
}

int64_t npy_raw::numel() const {
    int64_t n = 1;
    for (int64_t d : shape) n *= d;
    return n;
}

static size_t element_size(const std::string & descr, const std::string & where) {
    std::string d = descr;
    if (d.size() >= 2 && (d[0] == '<' || d[0] == '|' || d[0] == '=')) d = d.substr(1);
    else if (d.size() >= 2 && d[0] == '>' && d != ">u1" && d != ">i1") fail("%s: big-endian arrays are not supported", where.c_str());
    if (d.find('O') != std::string::npos) fail("%s: object arrays (pickles) are not supported", where.c_str());
    if (d == "f4" || d == "i4" || d == "u4") return 4;
    if (d == "f8" || d == "i8" || d == "u8") return 8;
    if (d == "f2" || d == "i2" || d == "u2") return 2;
    if (d == "b1" || d == "u1" || d == "i1") return 1;
    if (d.size() > 1 && d[0] == 'U') {
        const std::string n = d.substr(1);
        if (n.size() > 6 || n.find_first_not_of("0123456789") != std::string::npos || std::stoul(n) == 0)
            fail("%s: unsupported dtype '%s' (a string length of 1 to 999999 characters)", where.c_str(), descr.c_str());
        return 4 * size_t(std::stoul(n));
    }
    fail("%s: unsupported dtype '%s'", where.c_str(), descr.c_str());
}

// "(3, 4)", "(5,)", "()": the dimensions, each checked for overflow.
static std::vector<int64_t> parse_shape(const std::string & text, const std::string & where) {
    std::vector<int64_t> shape;
    for (size_t i = 0; i < text.size();) {
        if (text[i] < '0' || text[i] > '9') {
            if (text[i] == '-') fail("%s: shape %s has a negative dimension", where.c_str(), text.c_str());
            ++i;
            continue;
        }
        int64_t d = 0;
        for (; i < text.size() && text[i] >= '0' && text[i] <= '9'; ++i)
            if (__builtin_mul_overflow(d, 10, &d) || __builtin_add_overflow(d, text[i] - '0', &d))
                fail("%s: shape %s has a dimension too large", where.c_str(), text.c_str());
        shape.push_back(d);
        if (int(shape.size()) > limits::max_dims) fail("%s: shape %s has more than %d dimensions", where.c_str(), text.c_str(), limits::max_dims);
    }
    return shape;
}

npy_raw decode_npy(const std::string & b, const std::string & where) {
    if (b.size() < 10 || std::memcmp(b.data(), "\x93NUMPY", 6) != 0) fail("%s: not a .npy file (bad magic)", where.c_str());
    const int major = uint8_t(b[6]);
    size_t hlen = 0, off = 0;
    if (major == 1) {
        hlen = uint8_t(b[8]) | (size_t(uint8_t(b[9])) << 8);
        off = 10;
    } else if (major == 2 || major == 3) {
        if (b.size() < 12) fail("%s: truncated .npy header", where.c_str());
        hlen = uint8_t(b[8]) | (size_t(uint8_t(b[9])) << 8) | (size_t(uint8_t(b[10])) << 16) | (size_t(uint8_t(b[11])) << 24);
        off = 12;
    } else {
        fail("%s: unsupported .npy version %d", where.c_str(), major);
    }
    if (off + hlen > b.size()) fail("%s: truncated .npy header", where.c_str());
    const std::string h = b.substr(off, hlen);
    npy_raw a;
    a.descr = header_field(h, "descr");
    const std::string order = header_field(h, "fortran_order");
    const std::string shape = header_field(h, "shape");
    if (a.descr.empty() || order.empty() || shape.empty()) fail("%s: malformed .npy header", where.c_str());
    if (order.find("True") != std::string::npos) fail("%s: Fortran-order arrays are not supported (save with np.ascontiguousarray)", where.c_str());
    a.shape = parse_shape(shape, where);
    // The declared shape is checked against the bytes present before anything is allocated.
    const auto numel = limits::checked_numel(a.shape);
    const auto need = numel ? limits::checked_mul(*numel, int64_t(element_size(a.descr, where))) : std::nullopt;
    if (!numel || *numel > limits::max_elements || !need)
        fail("%s: shape %s is too large (at most %lld elements)", where.c_str(), shape.c_str(), (long long) limits::max_elements);
    if (b.size() - off - hlen < uint64_t(*need))
        fail("%s: truncated .npy data (shape %s needs %lld bytes, the file has %zu)", where.c_str(), shape.c_str(), (long long) *need, b.size() - off - hlen);
    a.bytes = b.substr(off + hlen, size_t(*need));
    return a;
}

std::vector<float> npy_to_f32(const npy_raw & a, const std::string & where) {
    std::string d = a.descr;
    if (d.size() == 3 && (d[0] == '<' || d[0] == '|' || d[0] == '=')) d = d.substr(1);
    const int64_t n = a.numel();
    std::vector<float> out(static_cast<size_t>(n));
    const char * p = a.bytes.data();
    auto load = [&](auto tag, int64_t i) {
        decltype(tag) x;
        std::memcpy(&x, p + size_t(i) * sizeof(x), sizeof(x));
        return float(x);
    };
    for (int64_t i = 0; i < n; ++i) {
        if (d == "f4") out[size_t(i)] = load(float{}, i);
        else if (d == "f8") out[size_t(i)] = load(double{}, i);
        else if (d == "i4") out[size_t(i)] = load(int32_t{}, i);
        else if (d == "u4") out[size_t(i)] = load(uint32_t{}, i);
        else if (d == "i8") out[size_t(i)] = load(int64_t{}, i);
        else if (d == "u8") out[size_t(i)] = load(uint64_t{}, i);
        else if (d == "i2") out[size_t(i)] = load(int16_t{}, i);
        else if (d == "u2") out[size_t(i)] = load(uint16_t{}, i);
        else if (d == "i1") out[size_t(i)] = load(int8_t{}, i);
        else if (d == "u1" || d == "b1") out[size_t(i)] = load(uint8_t{}, i);
        else fail("%s: dtype '%s' is not numeric (float16 is not supported)", where.c_str(), a.descr.c_str());
    }
    return out;
}

npy_array read_npy(const std::string & path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) fail("%s: cannot open", path.c_str());
    std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    npy_raw r = decode_npy(bytes, path);
    npy_array a;
    a.shape = r.shape;
    a.descr = r.descr;
    a.data = npy_to_f32(r, path);
    return a;
}

std::string encode_npy(const std::string & descr, const std::vector<int64_t> & shape, const void * data, size_t nbytes) {
    std::string sh = "(";
    for (size_t i = 0; i < shape.size(); ++i) {
        sh += std::to_string(shape[i]);
        if (shape.size() == 1 || i + 1 < shape.size()) sh += ",";
        if (i + 1 < shape.size()) sh += " ";
    }
    sh += ")";
    std::string h = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + sh + ", }";
    const size_t total = 10 + h.size() + 1;
    h.append((64 - total % 64) % 64, ' ');
    h += '\n';
    std::string out("\x93NUMPY\x01\x00", 8);
    out += char(h.size() & 0xff);
    out += char(h.size() >> 8);
    out += h;
    out.append(static_cast<const char *>(data), nbytes);
    return out;
}

void write_npy(const std::string & path, const std::vector<int64_t> & shape, const float * data) {
    int64_t n = 1;
    for (int64_t d : shape) n *= d;
    write_file_atomically(path, encode_npy("<f4", shape, data, size_t(n) * sizeof(float)));
}

} // namespace mdmp
