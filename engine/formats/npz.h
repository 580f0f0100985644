// NumPy .npz archives: a zip of .npy members (read stored or deflated, written stored), without pickles.
#pragma once
#include "engine/formats/npy.h"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace mdmp {

std::string utf8_to_utf32le(const std::string & s);
std::string utf32le_to_utf8(const std::string & s);

class npz_writer {
public:
    void add_f32(const std::string & name, const std::vector<int64_t> & shape, const std::vector<float> & v);
    void add_i64(const std::string & name, int64_t v);
    void add_f32_scalar(const std::string & name, float v);
    void add_string(const std::string & name, const std::string & utf8); // 0-d unicode array
    // Writes the archive through a temporary name renamed when complete.
    void write(const std::string & path) const;

private:
    std::vector<std::pair<std::string, std::string>> members_; // name.npy, bytes
};

class npz_file {
public:
    explicit npz_file(const std::string & path); // throws naming the file
    // An archive already in memory; `name` stands for the path in messages.
    static npz_file from_bytes(const std::string & bytes, const std::string & name);
    const std::string & path() const { return path_; }
    bool has(const std::string & name) const { return arrays_.count(name) != 0; }
    const npy_raw & raw(const std::string & name) const;
    std::vector<float> f32(const std::string & name, const std::vector<int64_t> & shape) const; // exact shape
    std::vector<float> f32(const std::string & name) const;
    int64_t i64(const std::string & name) const; // 0-d integer
    float scalar(const std::string & name) const;
    std::string string(const std::string & name) const;
    std::vector<std::string> names() const;

private:
    npz_file() = default;
    void parse(const std::string & bytes);
    std::string path_;
    std::map<std::string, npy_raw> arrays_;
};

} // namespace mdmp
