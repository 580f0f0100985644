#include "engine/core/atomic-file.h"

#include "engine/core/error.h"

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <filesystem>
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

int remove_stale_temporaries(const std::string & dir) {
    namespace fs = std::filesystem;
    std::error_code ec;
    int removed = 0;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        const size_t at = name.rfind(".tmp-");
        if (at == std::string::npos) continue;
        std::string pid_text = name.substr(at + 5);
        if (pid_text.size() > 4 && pid_text.compare(pid_text.size() - 4, 4, ".mp4") == 0) pid_text.resize(pid_text.size() - 4);
        if (pid_text.empty() || pid_text.find_first_not_of("0123456789") != std::string::npos || pid_text.size() > 9) continue;
        const pid_t pid = pid_t(std::stol(pid_text));
        if (pid <= 0 || ::kill(pid, 0) == 0 || errno != ESRCH) continue;
        std::error_code rm;
        if (fs::remove(it->path(), rm)) ++removed;
    }
    return removed;
}

} // namespace mdmp
