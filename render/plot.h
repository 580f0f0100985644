// Line plots as PNG images, drawn on the CPU (OpenCV lines, the project's glyph cache for text, the
// project's PNG encoder): the figures of `mdmp eval` (docs/evaluation.md). No GL.
//
//   plot_spec p{.title = "MPJPE by horizon", .x_label = "horizon (s)", .y_label = "mm"};
//   p.series.push_back({.label = "text", .x = hs, .y = mm, .color = {0.85f, 0.4f, 0.1f, 1}});
//   write_file_atomically("mpjpe.png", plot_png(p));     // throws mdmp::error (no font, empty plot)
#pragma once
#include "render/scene.h"

#include <string>
#include <vector>

namespace mdmp::render {

struct plot_series {
    std::string label;
    std::vector<double> x{}, y{}; // points with a non-finite y are left out (the line breaks there)
    rgba color{0.2f, 0.3f, 0.7f, 1};
    bool dashed = false;
    bool markers = true;
};

struct plot_spec {
    std::string title{}, x_label{}, y_label{};
    int width = 960, height = 600; // pixels
    std::vector<plot_series> series{};
    bool y_from_zero = true;       // the y axis starts at 0 (else at the smallest value)
    double y_max = 0;              // > 0: fixed top of the y axis
};

// Nice round tick values covering [lo, hi], about `n` of them.
std::vector<double> nice_ticks(double lo, double hi, int n = 6);

// The PNG file of the plot. Throws mdmp::error when no series has a finite point or the font is missing.
std::string plot_png(const plot_spec & p);

} // namespace mdmp::render
