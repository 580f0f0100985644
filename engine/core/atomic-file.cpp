#include "engine/core/atomic-file.h"

#include "engine/core/error.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <unistd.h>

namespace mdmp {

void check_writable(const std::string & path) {
    const std::string probe = path + ".tmp-" + std::to_string(::getpid());
    FILE * f = std::fopen(probe.c_str(), "wb");
    if (!f) fail("%s: cannot write here: %s", path.c_str(), std::strerror(errno));
    std::fclose(f);
    std::remove(probe.c_str());
}

void write_file_atomically(const std::string & path, const std::string & bytes) {
    const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
    FILE * f = std::fopen(tmp.c_str(), "wb");
    if (!f) fail("%s: cannot open for writing: %s", path.c_str(), std::strerror(errno));
    const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    const bool closed = std::fclose(f) == 0;
    if (!ok || !closed) {
        std::remove(tmp.c_str());
        fail("%s: write failed (disk full?)", path.c_str());
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        const int e = errno;
        std::remove(tmp.c_str());
        fail("%s: cannot rename the finished file into place: %s", path.c_str(), std::strerror(e));
    }
}

} // namespace mdmp
