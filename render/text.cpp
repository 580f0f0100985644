#include "render/text.h"

#include "engine/core/error.h"

#include <ft2build.h>
#include FT_FREETYPE_H
#include FT_SYNTHESIS_H

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace mdmp::render {

namespace {

// Code points with the byte offset each starts at.
struct code_point { uint32_t cp; size_t at; };

std::vector<code_point> decode_utf8(const std::string & s) {
    std::vector<code_point> out;
    for (size_t i = 0; i < s.size();) {
        const unsigned char c = static_cast<unsigned char>(s[i]);
        int n = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
        if (n == 0 || i + size_t(n) > s.size()) {
            out.push_back({0xFFFD, i});
            ++i;
            continue;
        }
        uint32_t cp = n == 1 ? c : n == 2 ? (c & 0x1F) : n == 3 ? (c & 0x0F) : (c & 0x07);
        for (int k = 1; k < n; ++k) cp = (cp << 6) | (static_cast<unsigned char>(s[i + size_t(k)]) & 0x3F);
        out.push_back({cp, i});
        i += size_t(n);
    }
    return out;
}

// The span a byte belongs to; nullptr: the overlay's own style.
const text_span * span_at(const std::vector<text_span> & spans, size_t at) {
    for (const text_span & s : spans)
        if (at >= s.begin && at < s.end) return &s;
    return nullptr;
}

} // namespace

std::string default_font_path() {
    if (const char * f = std::getenv("MDMP_FONT"); f && *f) return f;
    return MDMP_DEFAULT_FONT;
}

struct text_renderer::ft {
    FT_Library lib = nullptr;
    FT_Face face = nullptr;
    int size = 0;
    ~ft() {
        if (face) FT_Done_Face(face);
        if (lib) FT_Done_FreeType(lib);
    }
};

text_renderer::text_renderer(const std::string & font_path) : ft_(std::make_unique<ft>()) {
    if (FT_Init_FreeType(&ft_->lib) != 0) fail("FreeType could not be initialised");
    if (FT_New_Face(ft_->lib, font_path.c_str(), 0, &ft_->face) != 0)
        fail("%s: cannot load the font (install fonts-dejavu-core or set MDMP_FONT)", font_path.c_str());
}

text_renderer::~text_renderer() = default;

const text_renderer::glyph & text_renderer::get(uint32_t cp, int size_px, bool bold) {
    const auto key = std::make_tuple(cp, size_px, bold);
    auto it = cache_.find(key);
    if (it != cache_.end()) return it->second;
    if (ft_->size != size_px) {
        FT_Set_Pixel_Sizes(ft_->face, 0, FT_UInt(size_px));
        ft_->size = size_px;
    }
    glyph g;
    if (FT_Load_Char(ft_->face, cp, bold ? FT_LOAD_NO_BITMAP : FT_LOAD_RENDER) == 0) {
        const FT_GlyphSlot s = ft_->face->glyph;
        if (bold) { // synthetic bold: the outline grown by about 1/24 em, then rasterised
            FT_GlyphSlot_Embolden(s);
            FT_Render_Glyph(s, FT_RENDER_MODE_NORMAL);
        }
        g.w = int(s->bitmap.width);
        g.h = int(s->bitmap.rows);
        g.left = s->bitmap_left;
        g.top = s->bitmap_top;
        g.advance = int(s->advance.x >> 6);
        g.alpha.resize(size_t(g.w) * size_t(g.h));
        for (int y = 0; y < g.h; ++y)
            std::copy_n(s->bitmap.buffer + std::ptrdiff_t(y) * s->bitmap.pitch, g.w, g.alpha.begin() + std::ptrdiff_t(y) * g.w);
    }
    return cache_.emplace(key, std::move(g)).first->second;
}

int text_renderer::measure(const std::string & utf8, int size_px, const std::vector<text_span> & spans) {
    int w = 0;
    for (const code_point & c : decode_utf8(utf8)) {
        const text_span * sp = span_at(spans, c.at);
        w += get(c.cp, size_px, sp && sp->bold).advance;
    }
    return w;
}

void text_renderer::draw(cv::Mat & img, const std::vector<text_overlay> & texts) {
    CV_Assert(img.type() == CV_8UC3);
    for (const text_overlay & t : texts) {
        if (t.text.empty()) continue;
        const int size = t.size_px > 0 ? int(std::lround(t.size_px)) : std::max(9, img.rows / 30);
        const int margin = std::max(4, size / 2), line_h = int(std::lround(std::max(float(size), img.rows / 28.0f) * 1.5f));
        const int w = measure(t.text, size, t.spans);
        int x = margin, baseline = 0;
        const bool top = t.anchor == text_anchor::top_left || t.anchor == text_anchor::top_right || t.anchor == text_anchor::top_center;
        if (t.anchor == text_anchor::top_right || t.anchor == text_anchor::bottom_right) x = img.cols - margin - w;
        if (t.anchor == text_anchor::top_center) x = (img.cols - w) / 2;
        baseline = top ? margin + size + t.line * line_h : img.rows - margin - int(0.3f * size) - t.line * line_h;
        auto blend = [&](int px, int py, const rgba & c, float a) {
            if (px < 0 || py < 0 || px >= img.cols || py >= img.rows || a <= 0) return;
            uint8_t * p = img.ptr<uint8_t>(py) + 3 * px;
            for (int k = 0; k < 3; ++k) {
                const float src = c[size_t(2 - k)] * 255.0f; // BGR
                p[k] = uint8_t(std::lround(p[k] + (src - p[k]) * a));
            }
        };
        const int pad = std::max(2, size / 4), box_top = baseline - size - pad, box_bottom = baseline + int(0.3f * size) + pad;
        auto fill = [&](int x0, int x1, const rgba & c) {
            for (int py = box_top; py < box_bottom; ++py)
                for (int px = x0; px < x1; ++px) blend(px, py, c, c[3]);
        };
        if (t.box[3] > 0) fill(x - pad, x + w + pad, t.box);
        const std::vector<code_point> cps = decode_utf8(t.text);
        if (!t.spans.empty()) { // span boxes first, so no glyph is covered by a neighbour's box
            int pen = x;
            const text_span * cur = nullptr;
            int start = x;
            for (size_t i = 0; i <= cps.size(); ++i) {
                const text_span * sp = i < cps.size() ? span_at(t.spans, cps[i].at) : nullptr;
                if (sp != cur) {
                    if (cur && cur->box[3] > 0) fill(start - pad, pen + pad, cur->box);
                    cur = sp;
                    start = pen;
                }
                if (i < cps.size()) pen += get(cps[i].cp, size, sp && sp->bold).advance;
            }
        }
        int pen = x;
        for (const code_point & c : cps) {
            const text_span * sp = span_at(t.spans, c.at);
            const rgba & color = sp ? sp->color : t.color;
            const glyph & g = get(c.cp, size, sp && sp->bold);
            for (int gy = 0; gy < g.h; ++gy)
                for (int gx = 0; gx < g.w; ++gx) {
                    const uint8_t a = g.alpha[size_t(gy) * size_t(g.w) + size_t(gx)];
                    if (a) blend(pen + g.left + gx, baseline - g.top + gy, color, color[3] * float(a) / 255.0f);
                }
            pen += g.advance;
        }
    }
}

} // namespace mdmp::render
