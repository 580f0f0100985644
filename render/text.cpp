#include "render/text.h"

#include "engine/core/error.h"

#include <ft2build.h>
#include FT_FREETYPE_H
#include FT_SYNTHESIS_H

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstddef>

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

struct glyph_cache::ft {
    FT_Library lib = nullptr;
    FT_Face face = nullptr;
    int size = 0;
    ~ft() {
        if (face) FT_Done_Face(face);
        if (lib) FT_Done_FreeType(lib);
    }
};

glyph_cache::glyph_cache(const std::string & font_path) : ft_(std::make_unique<ft>()) {
    if (FT_Init_FreeType(&ft_->lib) != 0) fail("FreeType could not be initialised");
    if (FT_New_Face(ft_->lib, font_path.c_str(), 0, &ft_->face) != 0)
        fail("%s: cannot load the font (install fonts-dejavu-core or set MDMP_FONT)", font_path.c_str());
}

glyph_cache::~glyph_cache() = default;

const glyph_bitmap & glyph_cache::get(uint32_t cp, int size_px, bool bold) {
    const auto key = std::make_tuple(cp, size_px, bold);
    auto it = cache_.find(key);
    if (it != cache_.end()) return it->second;
    if (ft_->size != size_px) {
        FT_Set_Pixel_Sizes(ft_->face, 0, FT_UInt(size_px));
        ft_->size = size_px;
    }
    glyph_bitmap g;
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

int glyph_cache::measure(const std::string & utf8, int size_px, const std::vector<text_span> & spans) {
    int w = 0;
    for (const code_point & c : decode_utf8(utf8)) {
        const text_span * sp = span_at(spans, c.at);
        w += get(c.cp, size_px, sp && sp->bold).advance;
    }
    return w;
}

namespace {

// One overlay: its box, its span boxes (before any glyph, so no glyph is covered by a neighbour's box),
// then its glyphs.
void layout_one(const text_overlay & t, int width, int height, glyph_cache & glyphs, std::vector<text_quad> & out) {
    const int size = t.size_px > 0 ? int(std::lround(t.size_px)) : std::max(9, height / 30);
    const int margin = std::max(4, size / 2), line_h = int(std::lround(std::max(float(size), float(height) / 28.0f) * 1.5f));
    const int w = glyphs.measure(t.text, size, t.spans);
    int x = margin;
    const bool top = t.anchor == text_anchor::top_left || t.anchor == text_anchor::top_right || t.anchor == text_anchor::top_center;
    if (t.anchor == text_anchor::top_right || t.anchor == text_anchor::bottom_right) x = width - margin - w;
    if (t.anchor == text_anchor::top_center) x = (width - w) / 2;
    const int baseline = top ? margin + size + t.line * line_h : height - margin - int(0.3f * size) - t.line * line_h;
    const int pad = std::max(2, size / 4), box_top = baseline - size - pad, box_bottom = baseline + int(0.3f * size) + pad;
    auto box = [&](int x0, int x1, const rgba & c) {
        if (x1 > x0 && box_bottom > box_top) out.push_back({x0, box_top, x1 - x0, box_bottom - box_top, c, nullptr});
    };
    if (t.box[3] > 0) box(x - pad, x + w + pad, t.box);
    const std::vector<code_point> cps = decode_utf8(t.text);
    if (!t.spans.empty()) {
        int pen = x, start = x;
        const text_span * cur = nullptr;
        for (size_t i = 0; i <= cps.size(); ++i) {
            const text_span * sp = i < cps.size() ? span_at(t.spans, cps[i].at) : nullptr;
            if (sp != cur) {
                if (cur && cur->box[3] > 0) box(start - pad, pen + pad, cur->box);
                cur = sp;
                start = pen;
            }
            if (i < cps.size()) pen += glyphs.get(cps[i].cp, size, sp && sp->bold).advance;
        }
    }
    int pen = x;
    for (const code_point & c : cps) {
        const text_span * sp = span_at(t.spans, c.at);
        const glyph_bitmap & g = glyphs.get(c.cp, size, sp && sp->bold);
        if (g.w > 0 && g.h > 0) out.push_back({pen + g.left, baseline - g.top, g.w, g.h, sp ? sp->color : t.color, &g});
        pen += g.advance;
    }
}

} // namespace

std::vector<text_quad> layout_text(const std::vector<text_overlay> & texts, int width, int height, glyph_cache & glyphs) {
    std::vector<text_quad> out;
    for (const text_overlay & t : texts)
        if (!t.text.empty()) layout_one(t, width, height, glyphs, out);
    return out;
}

text_renderer::text_renderer(const std::string & font_path) : glyphs_(font_path) {}

void text_renderer::draw(cv::Mat & img, const std::vector<text_overlay> & texts) {
    CV_Assert(img.type() == CV_8UC3);
    for (const text_quad & q : layout_text(texts, img.cols, img.rows, glyphs_)) {
        const int x0 = std::max(q.x, 0), x1 = std::min(q.x + q.w, img.cols);
        const int y0 = std::max(q.y, 0), y1 = std::min(q.y + q.h, img.rows);
        const float src[3] = {q.color[2] * 255.0f, q.color[1] * 255.0f, q.color[0] * 255.0f}; // BGR
        for (int py = y0; py < y1; ++py) {
            uint8_t * p = img.ptr<uint8_t>(py) + 3 * x0;
            const uint8_t * cov = q.glyph ? q.glyph->alpha.data() + size_t(py - q.y) * size_t(q.w) + size_t(x0 - q.x) : nullptr;
            for (int px = x0; px < x1; ++px, p += 3) {
                const float a = cov ? q.color[3] * float(*cov++) / 255.0f : q.color[3];
                if (a <= 0) continue;
                for (int k = 0; k < 3; ++k) p[k] = uint8_t(std::lround(p[k] + (src[k] - p[k]) * a));
            }
        }
    }
}

} // namespace mdmp::render
