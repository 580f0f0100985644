#include "render/plot.h"

#include "engine/core/error.h"
#include "render/png-encoder.h"
#include "render/text.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mdmp::render {

namespace {

cv::Scalar bgr(const rgba & c) { return cv::Scalar(255 * c[2], 255 * c[1], 255 * c[0]); }

std::vector<uint32_t> code_points(const std::string & s) {
    std::vector<uint32_t> out;
    for (size_t i = 0; i < s.size();) {
        const unsigned char c = static_cast<unsigned char>(s[i]);
        const int n = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
        if (n == 0 || i + size_t(n) > s.size()) {
            out.push_back(0xFFFD), ++i;
            continue;
        }
        uint32_t cp = n == 1 ? c : n == 2 ? (c & 0x1F) : n == 3 ? (c & 0x0F) : (c & 0x07);
        for (int k = 1; k < n; ++k) cp = (cp << 6) | (static_cast<unsigned char>(s[i + size_t(k)]) & 0x3F);
        out.push_back(cp);
        i += size_t(n);
    }
    return out;
}

// Text with its baseline at y; align 0 left, 1 centre, 2 right of x. vertical: rotated 90° (the y label).
void draw_text(cv::Mat & img, glyph_cache & g, const std::string & s, int x, int y, int px, int align, cv::Scalar color, bool bold = false) {
    const int w = g.measure(s, px);
    int pen = x - (align == 1 ? w / 2 : align == 2 ? w : 0);
    for (uint32_t cp : code_points(s)) {
        const glyph_bitmap & b = g.get(cp, px, bold);
        for (int r = 0; r < b.h; ++r)
            for (int c = 0; c < b.w; ++c) {
                const int X = pen + b.left + c, Y = y - b.top + r;
                if (X < 0 || Y < 0 || X >= img.cols || Y >= img.rows) continue;
                const float a = b.alpha[size_t(r) * size_t(b.w) + size_t(c)] / 255.0f;
                cv::Vec3b & d = img.at<cv::Vec3b>(Y, X);
                for (int k = 0; k < 3; ++k) d[k] = uchar(std::lround(d[k] + (color[k] - d[k]) * a));
            }
        pen += b.advance;
    }
}

std::string tick_text(double v, double step) {
    char buf[32];
    const int decimals = step >= 1 ? 0 : std::min(3, int(std::ceil(-std::log10(step) - 1e-9)));
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return buf;
}

} // namespace

std::vector<double> nice_ticks(double lo, double hi, int n) {
    if (!(hi > lo)) hi = lo + 1;
    const double raw = (hi - lo) / std::max(n, 1);
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    double step = mag;
    for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
        if (m * mag >= raw) {
            step = m * mag;
            break;
        }
    std::vector<double> t;
    for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) t.push_back(std::fabs(v) < step * 1e-9 ? 0.0 : v);
    return t;
}

std::string plot_png(const plot_spec & p) {
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (const plot_series & s : p.series)
        for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
            if (std::isfinite(s.y[i]) && std::isfinite(s.x[i])) x0 = std::min(x0, s.x[i]), x1 = std::max(x1, s.x[i]), y0 = std::min(y0, s.y[i]), y1 = std::max(y1, s.y[i]);
    if (!std::isfinite(x0)) fail("plot '%s': no finite point to draw", p.title.c_str());
    if (p.y_from_zero) y0 = std::min(0.0, y0);
    y1 += 0.04 * (y1 - y0); // headroom above the highest point
    if (p.y_max > 0) y1 = p.y_max;
    if (!(y1 > y0)) y1 = y0 + 1;
    if (!(x1 > x0)) x1 = x0 + 1;
    const std::vector<double> yt = nice_ticks(y0, y1), xt = nice_ticks(x0, x1, 8);
    y1 = std::max(y1, yt.back());
    y0 = std::min(y0, yt.front());

    glyph_cache g(default_font_path());
    const int W = p.width, H = p.height, px = std::max(11, H / 42);
    const int left = 5 * px + 10, right = 18, top = 2 * px + 16, bottom = 3 * px + 16;
    cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
    auto X = [&](double v) { return int(std::lround(left + (v - x0) / (x1 - x0) * (W - left - right))); };
    auto Y = [&](double v) { return int(std::lround(H - bottom - (v - y0) / (y1 - y0) * (H - top - bottom))); };
    const cv::Scalar grid(228, 228, 228), axis(90, 90, 90), ink(40, 40, 40);
    for (double v : yt) {
        cv::line(img, {left, Y(v)}, {W - right, Y(v)}, grid, 1, cv::LINE_AA);
        draw_text(img, g, tick_text(v, yt.size() > 1 ? yt[1] - yt[0] : 1), left - 6, Y(v) + px / 3, px, 2, ink);
    }
    for (double v : xt) {
        cv::line(img, {X(v), top}, {X(v), H - bottom}, grid, 1, cv::LINE_AA);
        draw_text(img, g, tick_text(v, xt.size() > 1 ? xt[1] - xt[0] : 1), X(v), H - bottom + px + 4, px, 1, ink);
    }
    cv::rectangle(img, {left, top}, {W - right, H - bottom}, axis, 1);
    draw_text(img, g, p.title, W / 2, top - px / 2 - 4, px * 5 / 4, 1, ink, true);
    draw_text(img, g, p.x_label, (left + W - right) / 2, H - 8, px, 1, ink);
    {   // the y label, rotated: drawn into a strip and turned.
        const int w = g.measure(p.y_label, px) + 4;
        cv::Mat strip(px * 2, std::max(w, 1), CV_8UC3, cv::Scalar(255, 255, 255)), turned;
        draw_text(strip, g, p.y_label, 2, px * 3 / 2, px, 0, ink);
        cv::rotate(strip, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
        const int yy = std::max(0, (top + H - bottom) / 2 - turned.rows / 2), hh = std::min(turned.rows, H - yy);
        turned(cv::Rect(0, 0, turned.cols, hh)).copyTo(img(cv::Rect(2, yy, turned.cols, hh)));
    }
    for (const plot_series & s : p.series) {
        const cv::Scalar c = bgr(s.color);
        std::vector<cv::Point> run;
        auto flush = [&] {
            for (size_t i = 1; i < run.size(); ++i) {
                if (!s.dashed) {
                    cv::line(img, run[i - 1], run[i], c, 2, cv::LINE_AA);
                    continue;
                }
                const cv::Point2d a = run[i - 1], b = run[i];
                const double len = std::hypot(b.x - a.x, b.y - a.y);
                for (double t = 0; t < len; t += 14) {
                    const double e = std::min(len, t + 8);
                    cv::line(img, a + (b - a) * (t / len), a + (b - a) * (e / len), c, 2, cv::LINE_AA);
                }
            }
            run.clear();
        };
        for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
            if (!std::isfinite(s.y[i])) {
                flush();
                continue;
            }
            const cv::Point q(X(s.x[i]), Y(std::min(s.y[i], y1)));
            run.push_back(q);
            if (s.markers) cv::circle(img, q, 3, c, cv::FILLED, cv::LINE_AA);
        }
        flush();
    }
    // Legend, top left inside the plot, on a white box over the lines.
    int legend_w = 0;
    for (const plot_series & s : p.series) legend_w = std::max(legend_w, g.measure(s.label, px));
    const int lx = left + 12, ly0 = top + 10, line_h = px + 8;
    cv::Mat box = img(cv::Rect(lx - 6, ly0 - 4, std::min(legend_w + 46, W - right - lx), std::min(int(p.series.size()) * line_h + 6, H - bottom - ly0)));
    box = box * 0.15 + cv::Scalar(255, 255, 255) * 0.85;
    for (size_t i = 0; i < p.series.size(); ++i) {
        const plot_series & s = p.series[i];
        const int ly = ly0 + int(i) * line_h + px / 2;
        for (int x = 0; x < 26; x += s.dashed ? 10 : 26) cv::line(img, {lx + x, ly}, {lx + std::min(26, x + (s.dashed ? 6 : 26)), ly}, bgr(s.color), 2, cv::LINE_AA);
        draw_text(img, g, s.label, lx + 34, ly + px / 2 - 1, px, 0, ink);
    }
    png_encoder enc;
    std::string out;
    enc.encode(img, out);
    return out;
}

} // namespace mdmp::render
