// NumPy .npy reading (float32/float64/int, C order, converted to float) and float32 writing.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace mdmp {

struct npy_array {
    std::vector<int64_t> shape;
    std::vector<float> data; // C order
    std::string descr;       // dtype as stored, e.g. "<f4"

    int64_t numel() const;
};

// Throws mdmp::error naming the file on a missing file, a bad header, Fortran order,
// an unsupported dtype or a truncated body.
npy_array read_npy(const std::string & path);

// Writes little-endian float32, C order, format version 1.0.
void write_npy(const std::string & path, const std::vector<int64_t> & shape, const float * data);

} // namespace mdmp
