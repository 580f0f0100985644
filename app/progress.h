// The one progress bar of mdmp (predict, sample, render): "\rLABEL [######        ] TEXT" on stderr,
// drawn only when stderr is a terminal and --quiet is not given; a newline ends it at the last step.
#pragma once
#include <cstdio>
#include <string>
#include <unistd.h>

namespace mdmp {

class progress_bar {
public:
    progress_bar(const char * label, bool quiet) : label_(label), on_(!quiet && isatty(2)) {}

    void show(int done, int total, const std::string & text) const {
        if (!on_) return;
        const int fill = total > 0 ? done * width / total : width;
        std::fprintf(stderr, "\r%s [%s%s] %s ", label_, std::string(size_t(fill), '#').c_str(), std::string(size_t(width - fill), ' ').c_str(), text.c_str());
        if (done >= total) std::fputc('\n', stderr);
        std::fflush(stderr);
    }

private:
    static constexpr int width = 30; // characters
    const char * label_;
    bool on_;
};

} // namespace mdmp
