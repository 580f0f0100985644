// Memory-mapped safetensors reader: tensors are views into the mapping, checked by name, dtype and shape.
#pragma once
#include <cstdint>
#include <deque>
#include <map>
#include <span>
#include <string>
#include <vector>

namespace mdmp {

enum class dtype { f32, f64, i64, i32, f16, bf16, u8, other };

const char * dtype_name(dtype t);
size_t dtype_size(dtype t);

struct tensor_view {
    std::string name;
    dtype type = dtype::other;
    std::vector<int64_t> shape;
    const void * data = nullptr;
    size_t nbytes = 0;

    int64_t numel() const;
    std::string shape_str() const;
};

std::string shape_str(const std::vector<int64_t> & shape);

// One tensor to write: dtype, shape and the raw little-endian bytes.
struct tensor_blob {
    dtype type = dtype::f32;
    std::vector<int64_t> shape;
    std::string bytes;
};

tensor_blob f32_blob(const std::vector<int64_t> & shape, std::span<const float> values);

// Writes a safetensors file (header padded to 8 bytes, tensors in name order) through a temporary
// name renamed when complete. Throws mdmp::error naming the file.
void write_safetensors(const std::string & path, const std::map<std::string, tensor_blob> & tensors,
                       const std::map<std::string, std::string> & metadata);

class safetensors_file {
public:
    safetensors_file() = default;
    explicit safetensors_file(const std::string & path); // throws mdmp::error naming the file
    // A view over safetensors bytes the caller keeps alive (e.g. a model compiled into the binary);
    // `name` stands for the path in messages.
    safetensors_file(std::span<const uint8_t> bytes, const std::string & name);
    ~safetensors_file();
    safetensors_file(const safetensors_file &) = delete;
    safetensors_file & operator=(const safetensors_file &) = delete;
    safetensors_file(safetensors_file && o) noexcept;
    safetensors_file & operator=(safetensors_file && o) noexcept;

    const std::string & path() const { return path_; }
    const std::map<std::string, std::string> & metadata() const { return metadata_; }
    const std::map<std::string, tensor_view> & tensors() const { return tensors_; }

    bool has(const std::string & name) const { return tensors_.count(name) != 0; }
    // Any dtype; throws if missing.
    const tensor_view & get(const std::string & name) const;
    // F32 with exactly this shape; throws naming file, tensor, expected and actual shape.
    std::span<const float> f32(const std::string & name, const std::vector<int64_t> & shape) const;
    // F32 of any shape (shape returned through the view).
    std::span<const float> f32(const std::string & name) const;
    std::span<const double> f64(const std::string & name) const;
    std::vector<int64_t> i64(const std::string & name) const; // I64 or I32, copied

private:
    void close();
    void parse(const uint8_t * bytes); // size_ bytes
    std::string path_;
    void * map_ = nullptr;
    size_t size_ = 0;
    std::map<std::string, std::string> metadata_;
    std::map<std::string, tensor_view> tensors_;
    std::deque<std::vector<uint64_t>> aligned_copies_; // for tensors stored unaligned
};

} // namespace mdmp
