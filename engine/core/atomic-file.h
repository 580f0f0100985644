// Outputs are written to a temporary name beside the target and renamed when complete, so a failed
// or interrupted write never leaves a partial file under the real name.
#pragma once
#include <string>

namespace mdmp {

void write_file_atomically(const std::string & path, const std::string & bytes);

// The one "can I write here" probe: creates and removes a temporary file beside `path`, so a command
// fails early (before minutes of sampling or rendering) with "PATH: cannot write here: reason".
void check_writable(const std::string & path);

// Removes from `dir` the temporary files that a killed run of this program left behind (NAME.tmp-PID,
// .NAME.tmp-PID.mp4) when process PID no longer runs; returns how many. Files of running processes stay.
int remove_stale_temporaries(const std::string & dir);

} // namespace mdmp
