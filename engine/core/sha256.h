// SHA-256 (FIPS 180-4), for model identity in results files.
#pragma once
#include <string>

namespace mdmp {
std::string sha256_hex(const std::string & data);
}
