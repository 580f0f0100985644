// Errors carry their context (file, tensor, field) in the message; callers print what() once.
#pragma once
#include <stdexcept>
#include <string>

namespace mdmp {

// The work failed: a missing or damaged file, a wrong shape, an unwritable output (mdmp exits with 1).
struct error : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// The command line (or a scripted render's JSON) was wrong: an unknown option, a missing value, a bad
// number, a value out of range (mdmp exits with 2). The message names the option or the JSON pointer.
struct usage_error : error {
    using error::error;
};

// Formats like printf; throws mdmp::error.
[[noreturn]] void fail(const char * fmt, ...) __attribute__((format(printf, 1, 2)));
// Formats like printf; throws mdmp::usage_error.
[[noreturn]] void fail_usage(const char * fmt, ...) __attribute__((format(printf, 1, 2)));

std::string format(const char * fmt, ...) __attribute__((format(printf, 1, 2)));

} // namespace mdmp
