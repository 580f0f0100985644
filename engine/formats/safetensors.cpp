#include "engine/formats/safetensors.h"

#include "engine/core/atomic-file.h"
#include "engine/core/error.h"
#include "engine/core/size-limits.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <fstream>
#include <cstring>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

namespace mdmp {

const char * dtype_name(dtype t) {
    switch (t) {
        case dtype::f32: return "F32";
        case dtype::f64: return "F64";
        case dtype::i64: return "I64";
        case dtype::i32: return "I32";
        case dtype::f16: return "F16";
        case dtype::bf16: return "BF16";
        case dtype::u8: return "U8";
        default: return "?";
    }
}

size_t dtype_size(dtype t) {
    switch (t) {
        case dtype::f64: case dtype::i64: return 8;
        case dtype::f32: case dtype::i32: return 4;
        case dtype::f16: case dtype::bf16: return 2;
        case dtype::u8: return 1;
        default: return 0;
    }
}

static dtype parse_dtype(const std::string & s) {
    if (s == "F32") return dtype::f32;
    if (s == "F64") return dtype::f64;
    if (s == "I64") return dtype::i64;
    if (s == "I32") return dtype::i32;
    if (s == "F16") return dtype::f16;
    if (s == "BF16") return dtype::bf16;
    if (s == "U8") return dtype::u8;
    return dtype::other;
}

int64_t tensor_view::numel() const {
    int64_t n = 1;
    for (int64_t d : shape) n *= d;
    return n;
}

std::string shape_str(const std::vector<int64_t> & shape) {
    std::string s = "[";
    for (size_t i = 0; i < shape.size(); ++i) {
        if (i) s += ", ";
        s += std::to_string(shape[i]);
    }
    return s + "]";
}

std::string tensor_view::shape_str() const { return mdmp::shape_str(shape); }

safetensors_file::safetensors_file(const std::string & path) : path_(path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) fail("%s: cannot open: %s", path.c_str(), std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        fail("%s: not a regular file", path.c_str());
    }
    size_ = size_t(st.st_size);
    if (size_ < 8) {
        ::close(fd);
        fail("%s: truncated safetensors file (%zu bytes, the header length alone needs 8)", path.c_str(), size_);
    }
    map_ = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    ::close(fd);
    if (map_ == MAP_FAILED) {
        map_ = nullptr;
        fail("%s: mmap failed: %s", path.c_str(), std::strerror(errno));
    }
    try {
        parse(static_cast<const uint8_t *>(map_));
    } catch (...) {
        close();
        throw;
    }
}

safetensors_file::safetensors_file(std::span<const uint8_t> bytes, const std::string & name) : path_(name), size_(bytes.size()) {
    if (size_ < 8) fail("%s: truncated safetensors data (%zu bytes, the header length alone needs 8)", name.c_str(), size_);
    parse(bytes.data());
}

void safetensors_file::parse(const uint8_t * bytes) {
    const std::string & path = path_;
    uint64_t n = 0;
    for (int i = 7; i >= 0; --i) n = (n << 8) | bytes[i];
    if (n == 0 || n > size_ - 8) fail("%s: not a safetensors file or truncated (header length %llu, file size %zu)", path.c_str(), (unsigned long long) n, size_);
    nlohmann::json header;
    try {
        header = nlohmann::json::parse(reinterpret_cast<const char *>(bytes + 8), reinterpret_cast<const char *>(bytes + 8 + n));
    } catch (const std::exception & e) {
        fail("%s: corrupt safetensors header (not valid JSON): %s", path.c_str(), e.what());
    }
    if (!header.is_object()) fail("%s: corrupt safetensors header (not a JSON object)", path.c_str());
    const size_t data_begin = 8 + n;
    const size_t data_size = size_ - data_begin;
    for (auto it = header.begin(); it != header.end(); ++it) {
        const std::string & key = it.key();
        const auto & v = it.value();
        if (key == "__metadata__") {
            if (!v.is_object()) fail("%s: __metadata__ is not an object", path.c_str());
            for (auto m = v.begin(); m != v.end(); ++m) {
                if (!m.value().is_string()) fail("%s: __metadata__ entry '%s' is not a string", path.c_str(), m.key().c_str());
                metadata_[m.key()] = m.value().get<std::string>();
            }
            continue;
        }
        if (!v.is_object() || !v.contains("dtype") || !v.contains("shape") || !v.contains("data_offsets") ||
            !v["dtype"].is_string() || !v["shape"].is_array() || !v["data_offsets"].is_array() || v["data_offsets"].size() != 2)
            fail("%s: tensor '%s': malformed header entry (needs dtype, shape, data_offsets)", path.c_str(), key.c_str());
        tensor_view t;
        t.name = key;
        t.type = parse_dtype(v["dtype"].get<std::string>());
        if (t.type == dtype::other) fail("%s: tensor '%s': unsupported dtype %s", path.c_str(), key.c_str(), v["dtype"].get<std::string>().c_str());
        for (const auto & d : v["shape"]) {
            if (!d.is_number_integer() || d.get<int64_t>() < 0) fail("%s: tensor '%s': bad shape entry", path.c_str(), key.c_str());
            t.shape.push_back(d.get<int64_t>());
        }
        const auto & off = v["data_offsets"];
        if (!off[0].is_number_unsigned() || !off[1].is_number_unsigned()) fail("%s: tensor '%s': bad data_offsets", path.c_str(), key.c_str());
        const uint64_t b = off[0].get<uint64_t>(), e = off[1].get<uint64_t>();
        if (b > e || e > data_size)
            fail("%s: tensor '%s': data [%llu, %llu) lies outside the file's %zu data bytes (truncated file?)", path.c_str(), key.c_str(),
                 (unsigned long long) b, (unsigned long long) e, data_size);
        t.nbytes = size_t(e - b);
        if (int(t.shape.size()) > limits::max_dims) fail("%s: tensor '%s': shape has more than %d dimensions", path.c_str(), key.c_str(), limits::max_dims);
        const auto numel = limits::checked_numel(t.shape);
        const auto need = numel ? limits::checked_mul(*numel, int64_t(dtype_size(t.type))) : std::nullopt;
        if (!need || uint64_t(*need) != t.nbytes)
            fail("%s: tensor '%s': %zu bytes do not match shape %s of %s", path.c_str(), key.c_str(), t.nbytes, t.shape_str().c_str(), dtype_name(t.type));
        t.data = bytes + data_begin + b;
        if (reinterpret_cast<uintptr_t>(t.data) % dtype_size(t.type) != 0) {
            // The format does not promise alignment: keep an aligned copy of such tensors.
            // At least one word, so an empty tensor's pointer is not null either.
            auto & copy = aligned_copies_.emplace_back(std::max<size_t>(1, (t.nbytes + 7) / 8));
            std::memcpy(copy.data(), t.data, t.nbytes);
            t.data = copy.data();
        }
        tensors_.emplace(key, std::move(t));
    }
}

safetensors_file::~safetensors_file() { close(); }

void safetensors_file::close() {
    if (map_) ::munmap(map_, size_);
    map_ = nullptr;
    size_ = 0;
}

safetensors_file::safetensors_file(safetensors_file && o) noexcept { *this = std::move(o); }

safetensors_file & safetensors_file::operator=(safetensors_file && o) noexcept {
    if (this != &o) {
        close();
        path_ = std::move(o.path_);
        map_ = o.map_;
        size_ = o.size_;
        metadata_ = std::move(o.metadata_);
        tensors_ = std::move(o.tensors_);
        aligned_copies_ = std::move(o.aligned_copies_);
        o.map_ = nullptr;
        o.size_ = 0;
    }
    return *this;
}

const tensor_view & safetensors_file::get(const std::string & name) const {
    auto it = tensors_.find(name);
    if (it == tensors_.end()) fail("%s: missing tensor '%s'", path_.c_str(), name.c_str());
    return it->second;
}

std::span<const float> safetensors_file::f32(const std::string & name) const {
    const tensor_view & t = get(name);
    if (t.type != dtype::f32) fail("%s: tensor '%s' has dtype %s, expected F32", path_.c_str(), name.c_str(), dtype_name(t.type));
    return {static_cast<const float *>(t.data), size_t(t.numel())};
}

std::span<const float> safetensors_file::f32(const std::string & name, const std::vector<int64_t> & shape) const {
    const tensor_view & t = get(name);
    if (t.type != dtype::f32) fail("%s: tensor '%s' has dtype %s, expected F32", path_.c_str(), name.c_str(), dtype_name(t.type));
    if (t.shape != shape)
        fail("%s: tensor '%s' has wrong shape; expected %s, got %s", path_.c_str(), name.c_str(), shape_str(shape).c_str(), t.shape_str().c_str());
    return {static_cast<const float *>(t.data), size_t(t.numel())};
}

std::span<const double> safetensors_file::f64(const std::string & name) const {
    const tensor_view & t = get(name);
    if (t.type != dtype::f64) fail("%s: tensor '%s' has dtype %s, expected F64", path_.c_str(), name.c_str(), dtype_name(t.type));
    return {static_cast<const double *>(t.data), size_t(t.numel())};
}

std::vector<int64_t> safetensors_file::i64(const std::string & name) const {
    const tensor_view & t = get(name);
    std::vector<int64_t> out(size_t(t.numel()));
    if (t.type == dtype::i64) {
        if (t.nbytes) std::memcpy(out.data(), t.data, t.nbytes); // an empty tensor: both may be null
    } else if (t.type == dtype::i32) {
        const auto * p = static_cast<const int32_t *>(t.data);
        for (size_t i = 0; i < out.size(); ++i) out[i] = p[i];
    } else {
        fail("%s: tensor '%s' has dtype %s, expected I64 or I32", path_.c_str(), name.c_str(), dtype_name(t.type));
    }
    return out;
}

tensor_blob f32_blob(const std::vector<int64_t> & shape, std::span<const float> values) {
    return tensor_blob{dtype::f32, shape, std::string(reinterpret_cast<const char *>(values.data()), values.size() * sizeof(float))};
}

void write_safetensors(const std::string & path, const std::map<std::string, tensor_blob> & tensors,
                       const std::map<std::string, std::string> & metadata) {
    nlohmann::json h = nlohmann::json::object();
    if (!metadata.empty()) h["__metadata__"] = metadata;
    size_t offset = 0;
    for (const auto & [name, t] : tensors) {
        h[name] = {{"dtype", dtype_name(t.type)}, {"shape", t.shape}, {"data_offsets", {offset, offset + t.bytes.size()}}};
        offset += t.bytes.size();
    }
    std::string js = h.dump();
    js.append((8 - js.size() % 8) % 8, ' ');
    char len[8];
    const uint64_t n = js.size();
    for (int i = 0; i < 8; ++i) len[i] = char((n >> (8 * i)) & 0xff);
    std::string bytes(len, 8);
    bytes += js;
    for (const auto & [name, t] : tensors) bytes += t.bytes;
    write_file_atomically(path, bytes);
}

} // namespace mdmp
