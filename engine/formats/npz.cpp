#include "engine/formats/npz.h"

#include "engine/core/atomic-file.h"
#include "engine/core/error.h"
#include "engine/core/size-limits.h"
#include "engine/formats/safetensors.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <unistd.h>
#include <zlib.h>

namespace mdmp {

namespace {

uint32_t crc32_of(const std::string & s) {
    static const auto table = [] {
        std::array<uint32_t, 256> t{};
        for (uint32_t i = 0; i < 256; ++i) {
            uint32_t c = i;
            for (int k = 0; k < 8; ++k) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
            t[i] = c;
        }
        return t;
    }();
    uint32_t c = 0xFFFFFFFFu;
    for (unsigned char ch : s) c = table[(c ^ ch) & 0xff] ^ (c >> 8);
    return c ^ 0xFFFFFFFFu;
}

void put16(std::string & o, uint32_t v) {
    o += char(v & 0xff);
    o += char((v >> 8) & 0xff);
}
void put32(std::string & o, uint32_t v) {
    put16(o, v & 0xffff);
    put16(o, v >> 16);
}
uint32_t get16(const std::string & b, size_t at) { return uint8_t(b[at]) | (uint32_t(uint8_t(b[at + 1])) << 8); }
uint32_t get32(const std::string & b, size_t at) { return get16(b, at) | (get16(b, at + 2) << 16); }

} // namespace

std::string utf8_to_utf32le(const std::string & s) {
    std::string out;
    for (size_t i = 0; i < s.size();) {
        const unsigned char c = uint8_t(s[i]);
        uint32_t cp = 0;
        int n = 0;
        if (c < 0x80) cp = c, n = 1;
        else if ((c >> 5) == 6) cp = c & 0x1f, n = 2;
        else if ((c >> 4) == 14) cp = c & 0x0f, n = 3;
        else if ((c >> 3) == 30) cp = c & 0x07, n = 4;
        else fail("text is not valid UTF-8 (byte %zu)", i);
        if (i + size_t(n) > s.size()) fail("text is not valid UTF-8 (truncated at byte %zu)", i);
        for (int k = 1; k < n; ++k) cp = (cp << 6) | (uint8_t(s[i + size_t(k)]) & 0x3f);
        i += size_t(n);
        put32(out, cp);
    }
    return out;
}

std::string utf32le_to_utf8(const std::string & s) {
    std::string out;
    for (size_t i = 0; i + 4 <= s.size(); i += 4) {
        const uint32_t cp = get32(s, i);
        if (cp == 0) break; // numpy pads shorter strings with NULs
        if (cp < 0x80) out += char(cp);
        else if (cp < 0x800) out += char(0xC0 | (cp >> 6)), out += char(0x80 | (cp & 0x3f));
        else if (cp < 0x10000) out += char(0xE0 | (cp >> 12)), out += char(0x80 | ((cp >> 6) & 0x3f)), out += char(0x80 | (cp & 0x3f));
        else
            out += char(0xF0 | (cp >> 18)), out += char(0x80 | ((cp >> 12) & 0x3f)), out += char(0x80 | ((cp >> 6) & 0x3f)),
                out += char(0x80 | (cp & 0x3f));
    }
    return out;
}

void npz_writer::add_f32(const std::string & name, const std::vector<int64_t> & shape, const std::vector<float> & v) {
    int64_t n = 1;
    for (auto d : shape) n *= d;
    if (size_t(n) != v.size()) fail("npz: array '%s' has %zu values for shape %s", name.c_str(), v.size(), shape_str(shape).c_str());
    members_.emplace_back(name + ".npy", encode_npy("<f4", shape, v.data(), v.size() * sizeof(float)));
}

void npz_writer::add_i64(const std::string & name, int64_t v) { members_.emplace_back(name + ".npy", encode_npy("<i8", {}, &v, sizeof v)); }

void npz_writer::add_f32_scalar(const std::string & name, float v) { members_.emplace_back(name + ".npy", encode_npy("<f4", {}, &v, sizeof v)); }

void npz_writer::add_string(const std::string & name, const std::string & utf8) {
    std::string u = utf8_to_utf32le(utf8);
    const size_t n = std::max<size_t>(1, u.size() / 4);
    u.resize(n * 4, '\0');
    members_.emplace_back(name + ".npy", encode_npy("<U" + std::to_string(n), {}, u.data(), u.size()));
}

namespace {
constexpr uint32_t zip_version = 20; // 2.0: stored members, no zip64
constexpr size_t eocd_size = 22;    // end-of-central-directory record without its comment
} // namespace

void npz_writer::write(const std::string & path) const {
    std::string out, central;
    for (const auto & [name, data] : members_) {
        const uint32_t crc = crc32_of(data), size = uint32_t(data.size());
        if (data.size() > 0xFFFFFFF0u) fail("%s: array '%s' is too large for a zip32 archive", path.c_str(), name.c_str());
        const uint32_t offset = uint32_t(out.size());
        put32(out, 0x04034b50);
        put16(out, zip_version), put16(out, 0), put16(out, 0), put16(out, 0), put16(out, 0x21); // version, flags, stored, time, date (1980-01-01)
        put32(out, crc), put32(out, size), put32(out, size);
        put16(out, uint32_t(name.size())), put16(out, 0);
        out += name;
        out += data;
        put32(central, 0x02014b50);
        put16(central, zip_version), put16(central, zip_version), put16(central, 0), put16(central, 0), put16(central, 0), put16(central, 0x21);
        put32(central, crc), put32(central, size), put32(central, size);
        put16(central, uint32_t(name.size())), put16(central, 0), put16(central, 0), put16(central, 0), put16(central, 0);
        put32(central, 0), put32(central, offset);
        central += name;
        if (out.size() > 0xFFFFFFF0u) fail("%s: archive exceeds 4 GiB", path.c_str());
    }
    const uint32_t cd_offset = uint32_t(out.size());
    out += central;
    put32(out, 0x06054b50);
    put16(out, 0), put16(out, 0), put16(out, uint32_t(members_.size())), put16(out, uint32_t(members_.size()));
    put32(out, uint32_t(central.size())), put32(out, cd_offset), put16(out, 0);

    write_file_atomically(path, out);
}

npz_file::npz_file(const std::string & path) : path_(path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) fail("%s: cannot open", path.c_str());
    parse(std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>()));
}

npz_file npz_file::from_bytes(const std::string & bytes, const std::string & name) {
    npz_file z;
    z.path_ = name;
    z.parse(bytes);
    return z;
}

void npz_file::parse(const std::string & b) {
    const std::string & path = path_;
    if (b.size() < eocd_size) fail("%s: not an .npz file (too short)", path.c_str());
    size_t eocd = std::string::npos;
    for (size_t i = b.size() - eocd_size + 1; i-- > 0 && b.size() - i <= eocd_size + 65535;)
        if (get32(b, i) == 0x06054b50) {
            eocd = i;
            break;
        }
    if (eocd == std::string::npos) fail("%s: not an .npz file (no zip directory)", path.c_str());
    const uint32_t count = get16(b, eocd + 10), cd_size = get32(b, eocd + 12), cd_off = get32(b, eocd + 16);
    if (size_t(cd_off) + cd_size > b.size()) fail("%s: corrupt zip directory", path.c_str());
    size_t at = cd_off;
    for (uint32_t e = 0; e < count; ++e) {
        if (at + 46 > b.size() || get32(b, at) != 0x02014b50) fail("%s: corrupt zip directory entry %u", path.c_str(), e);
        const uint32_t method = get16(b, at + 10), crc = get32(b, at + 16), csize = get32(b, at + 20), usize = get32(b, at + 24);
        const uint32_t nlen = get16(b, at + 28), xlen = get16(b, at + 30), clen = get16(b, at + 32), loff = get32(b, at + 42);
        std::string name = b.substr(at + 46, nlen);
        at += 46 + nlen + xlen + clen;
        if (method != 0 && method != 8) fail("%s: member '%s' uses zip method %u (only stored and deflated are supported)", path.c_str(), name.c_str(), method);
        if (size_t(loff) + 30 > b.size() || get32(b, loff) != 0x04034b50) fail("%s: corrupt zip entry '%s'", path.c_str(), name.c_str());
        const size_t data = loff + 30 + get16(b, loff + 26) + get16(b, loff + 28);
        if (data + csize > b.size() || (method == 0 && csize != usize)) fail("%s: member '%s' is truncated", path.c_str(), name.c_str());
        if (name.size() > 4 && name.compare(name.size() - 4, 4, ".npy") == 0) name.resize(name.size() - 4);
        if (method == 0) {
            arrays_[name] = decode_npy(b.substr(data, usize), path + ": " + name);
        } else { // np.savez_compressed: raw deflate
            // The inflated size is declared by the file: bounded by what deflate can reach from csize.
            if (uint64_t(usize) > uint64_t(csize) * limits::max_deflate_ratio + 64)
                fail("%s: member '%s' declares %u bytes inflated from %u (more than deflate can reach)", path.c_str(), name.c_str(), usize, csize);
            std::string out(usize, '\0');
            z_stream zs{};
            zs.next_in = reinterpret_cast<Bytef *>(const_cast<char *>(b.data() + data));
            zs.avail_in = csize;
            zs.next_out = reinterpret_cast<Bytef *>(out.data());
            zs.avail_out = usize;
            if (inflateInit2(&zs, -MAX_WBITS) != Z_OK) fail("%s: zlib init failed", path.c_str());
            const int rc = inflate(&zs, Z_FINISH);
            inflateEnd(&zs);
            if (rc != Z_STREAM_END || zs.total_out != usize) fail("%s: member '%s' is corrupt (deflate stream)", path.c_str(), name.c_str());
            if (crc32_of(out) != crc) fail("%s: member '%s' fails its CRC check", path.c_str(), name.c_str());
            arrays_[name] = decode_npy(out, path + ": " + name);
        }
    }
}

const npy_raw & npz_file::raw(const std::string & name) const {
    auto it = arrays_.find(name);
    if (it == arrays_.end()) fail("%s: missing array '%s'", path_.c_str(), name.c_str());
    return it->second;
}

std::vector<float> npz_file::f32(const std::string & name) const { return npy_to_f32(raw(name), path_ + ": " + name); }

std::vector<float> npz_file::f32(const std::string & name, const std::vector<int64_t> & shape) const {
    const npy_raw & r = raw(name);
    if (r.shape != shape)
        fail("%s: array '%s' has shape %s, expected %s", path_.c_str(), name.c_str(), shape_str(r.shape).c_str(), shape_str(shape).c_str());
    return npy_to_f32(r, path_ + ": " + name);
}

int64_t npz_file::i64(const std::string & name) const {
    const npy_raw & r = raw(name);
    if (r.numel() != 1) fail("%s: array '%s' should be a scalar", path_.c_str(), name.c_str());
    if (r.descr == "<i8") {
        int64_t v;
        std::memcpy(&v, r.bytes.data(), 8);
        return v;
    }
    const float x = npy_to_f32(r, path_ + ": " + name)[0];
    if (!(std::fabs(x) < 9.2e18f) || x != std::floor(x)) fail("%s: array '%s' should be an integer (got %g)", path_.c_str(), name.c_str(), double(x));
    return int64_t(x);
}

float npz_file::scalar(const std::string & name) const {
    const npy_raw & r = raw(name);
    if (r.numel() != 1) fail("%s: array '%s' should be a scalar", path_.c_str(), name.c_str());
    return npy_to_f32(r, path_ + ": " + name)[0];
}

std::string npz_file::string(const std::string & name) const {
    const npy_raw & r = raw(name);
    if (r.descr.size() < 3 || r.descr[1] != 'U' || r.numel() != 1) fail("%s: array '%s' is not a unicode scalar", path_.c_str(), name.c_str());
    return utf32le_to_utf8(r.bytes);
}

std::vector<std::string> npz_file::names() const {
    std::vector<std::string> n;
    for (const auto & [k, v] : arrays_) n.push_back(k);
    return n;
}

} // namespace mdmp
