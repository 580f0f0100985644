// Outputs are written to a temporary name beside the target and renamed when complete, so a failed
// or interrupted write never leaves a partial file under the real name.
#pragma once
#include <string>

namespace mdmp {

void write_file_atomically(const std::string & path, const std::string & bytes);

// The one "can I write here" probe: creates and removes a temporary file beside `path`, so a command
// fails early (before minutes of sampling or rendering) with "PATH: cannot write here: reason".
void check_writable(const std::string & path);

} // namespace mdmp
