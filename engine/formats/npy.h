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

// In-memory encoding of one array: `descr` is numpy's dtype string ("<f4", "<i8", "<U12", ...).
std::string encode_npy(const std::string & descr, const std::vector<int64_t> & shape, const void * data, size_t nbytes);

// A parsed array with its raw little-endian bytes (any dtype).
struct npy_raw {
    std::string descr;
    std::vector<int64_t> shape;
    std::string bytes;
    int64_t numel() const;
};
// Parses .npy bytes; `where` names the file (and member) in errors.
npy_raw decode_npy(const std::string & bytes, const std::string & where);
// Converts a float/int array to float32 values; throws for other dtypes.
std::vector<float> npy_to_f32(const npy_raw & a, const std::string & where);

} // namespace mdmp
