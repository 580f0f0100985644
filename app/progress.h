// The one progress bar of mdmp (predict, sample, render, eval): "\rLABEL [######        ] TEXT" on stderr,
// drawn only when stderr is a terminal and --quiet is not given; a newline ends it at the last step.
#pragma once
#include <chrono>
#include <cstdio>
#include <string>
#include <unistd.h>

namespace mdmp {

// "ETA 1h02m", "ETA 3m05s", "ETA 12s" from the time spent on the first `fraction` of the work.
inline std::string eta_text(double elapsed_s, double fraction) {
    if (!(fraction > 0) || fraction >= 1) return fraction >= 1 ? "done" : "ETA --";
    const long s = long(elapsed_s * (1 - fraction) / fraction + 0.5);
    char buf[32];
    if (s >= 3600) std::snprintf(buf, sizeof buf, "ETA %ldh%02ldm", s / 3600, (s % 3600) / 60);
    else if (s >= 60) std::snprintf(buf, sizeof buf, "ETA %ldm%02lds", s / 60, s % 60);
    else std::snprintf(buf, sizeof buf, "ETA %lds", s);
    return buf;
}

class progress_bar {
public:
    progress_bar(const char * label, bool quiet) : label_(label), on_(!quiet && isatty(2)), t0_(std::chrono::steady_clock::now()) {}

    void show(int done, int total, const std::string & text) const {
        if (!on_) return;
        const int fill = total > 0 ? done * width / total : width;
        std::fprintf(stderr, "\r%s [%s%s] %s ", label_, std::string(size_t(fill), '#').c_str(), std::string(size_t(width - fill), ' ').c_str(), text.c_str());
        if (done >= total) std::fputc('\n', stderr);
        std::fflush(stderr);
    }
    // As show, with the remaining time estimated from the time since the bar was made.
    void show_eta(double done, double total, const std::string & text) const {
        if (!on_) return;
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
        show(int(done), int(total), text + "  " + eta_text(secs, total > 0 ? done / total : 1));
    }

private:
    static constexpr int width = 30; // characters
    const char * label_;
    bool on_;
    std::chrono::steady_clock::time_point t0_;
};

} // namespace mdmp
