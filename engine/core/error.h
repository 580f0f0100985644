// Errors carry their context (file, tensor, field) in the message; callers print what() once.
#pragma once
#include <stdexcept>
#include <string>

namespace mdmp {

struct error : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// Formats like printf; throws mdmp::error.
[[noreturn]] void fail(const char * fmt, ...) __attribute__((format(printf, 1, 2)));

std::string format(const char * fmt, ...) __attribute__((format(printf, 1, 2)));

} // namespace mdmp
