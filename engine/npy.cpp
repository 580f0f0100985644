#include "engine/npy.h"

#include "engine/error.h"

#include <cstring>
#include <fstream>
#include <regex>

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

npy_array read_npy(const std::string & path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) fail("%s: cannot open", path.c_str());
    char magic[8];
    if (!f.read(magic, 8) || std::memcmp(magic, "\x93NUMPY", 6) != 0) fail("%s: not a .npy file (bad magic)", path.c_str());
    const int major = uint8_t(magic[6]);
    uint32_t hlen = 0;
    if (major == 1) {
        uint8_t b[2];
        if (!f.read(reinterpret_cast<char *>(b), 2)) fail("%s: truncated .npy header", path.c_str());
        hlen = b[0] | (b[1] << 8);
    } else if (major == 2 || major == 3) {
        uint8_t b[4];
        if (!f.read(reinterpret_cast<char *>(b), 4)) fail("%s: truncated .npy header", path.c_str());
        hlen = b[0] | (b[1] << 8) | (b[2] << 16) | (uint32_t(b[3]) << 24);
    } else {
        fail("%s: unsupported .npy version %d", path.c_str(), major);
    }
    if (hlen > (1u << 20)) fail("%s: .npy header too large", path.c_str());
    std::string h(hlen, '\0');
    if (!f.read(h.data(), hlen)) fail("%s: truncated .npy header", path.c_str());

    npy_array a;
    a.descr = header_field(h, "descr");
    const std::string order = header_field(h, "fortran_order");
    const std::string shape = header_field(h, "shape");
    if (a.descr.empty() || order.empty() || shape.empty()) fail("%s: malformed .npy header", path.c_str());
    if (order.find("True") != std::string::npos) fail("%s: Fortran-order arrays are not supported (save with np.ascontiguousarray)", path.c_str());
    if (a.descr.find('O') != std::string::npos) fail("%s: object arrays (pickles) are not supported", path.c_str());
    static const std::regex num("[0-9]+");
    for (auto it = std::sregex_iterator(shape.begin(), shape.end(), num); it != std::sregex_iterator(); ++it) a.shape.push_back(std::stoll(it->str()));

    const int64_t n = a.numel();
    std::string d = a.descr;
    if (d.size() == 3 && (d[0] == '<' || d[0] == '|' || d[0] == '=')) d = d.substr(1);
    else if (d.size() == 3 && d[0] == '>') fail("%s: big-endian arrays are not supported", path.c_str());
    size_t esize = 0;
    if (d == "f4" || d == "i4" || d == "u4") esize = 4;
    else if (d == "f8" || d == "i8" || d == "u8") esize = 8;
    else if (d == "f2" || d == "i2" || d == "u2") esize = 2;
    else if (d == "b1" || d == "u1" || d == "i1") esize = 1;
    else fail("%s: unsupported dtype '%s'", path.c_str(), a.descr.c_str());

    std::vector<char> raw(size_t(n) * esize);
    if (!f.read(raw.data(), std::streamsize(raw.size())))
        fail("%s: truncated .npy data (shape %s needs %zu bytes)", path.c_str(), shape.c_str(), raw.size());
    a.data.resize(size_t(n));
    const char * p = raw.data();
    for (int64_t i = 0; i < n; ++i, p += esize) {
        float v = 0;
        if (d == "f4") { std::memcpy(&v, p, 4); }
        else if (d == "f8") { double x; std::memcpy(&x, p, 8); v = float(x); }
        else if (d == "i4") { int32_t x; std::memcpy(&x, p, 4); v = float(x); }
        else if (d == "u4") { uint32_t x; std::memcpy(&x, p, 4); v = float(x); }
        else if (d == "i8") { int64_t x; std::memcpy(&x, p, 8); v = float(x); }
        else if (d == "u8") { uint64_t x; std::memcpy(&x, p, 8); v = float(x); }
        else if (d == "i2") { int16_t x; std::memcpy(&x, p, 2); v = float(x); }
        else if (d == "u2") { uint16_t x; std::memcpy(&x, p, 2); v = float(x); }
        else if (d == "f2") fail("%s: float16 arrays are not supported", path.c_str());
        else if (d == "i1") v = float(int8_t(*p));
        else v = float(uint8_t(*p));
        a.data[size_t(i)] = v;
    }
    return a;
}

void write_npy(const std::string & path, const std::vector<int64_t> & shape, const float * data) {
    std::string sh = "(";
    int64_t n = 1;
    for (size_t i = 0; i < shape.size(); ++i) {
        sh += std::to_string(shape[i]);
        if (shape.size() == 1 || i + 1 < shape.size()) sh += ",";
        if (i + 1 < shape.size()) sh += " ";
        n *= shape[i];
    }
    sh += ")";
    std::string h = "{'descr': '<f4', 'fortran_order': False, 'shape': " + sh + ", }";
    const size_t total = 10 + h.size() + 1;
    h.append((64 - total % 64) % 64, ' ');
    h += '\n';
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    if (!f) fail("%s: cannot open for writing", path.c_str());
    const uint16_t hl = uint16_t(h.size());
    f.write("\x93NUMPY\x01\x00", 8);
    const char hb[2] = {char(hl & 0xff), char(hl >> 8)};
    f.write(hb, 2);
    f.write(h.data(), std::streamsize(h.size()));
    f.write(reinterpret_cast<const char *>(data), std::streamsize(size_t(n) * sizeof(float)));
    if (!f) fail("%s: write failed", path.c_str());
}

} // namespace mdmp
