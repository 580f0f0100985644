// Runs the built mdmp (MDMP_BINARY) with arguments, capturing its exit code, stdout and stderr in a
// test's temporary folder; stdin is /dev/null. For the command tests of tests/app/.
#pragma once
#include "tests/test-util.h"

#include <cstdlib>
#include <string>
#include <sys/wait.h>

namespace mdmp::test {

struct run_result {
    int code;
    std::string out, err;
};

inline run_result run(const temp_dir & d, const std::string & args) {
    const std::string cmd = std::string(MDMP_BINARY) + " " + args + " >" + d.file("stdout") + " 2>" + d.file("stderr") + " </dev/null";
    const int st = std::system(cmd.c_str());
    return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, read_bytes(d.file("stdout")), read_bytes(d.file("stderr"))};
}

} // namespace mdmp::test
