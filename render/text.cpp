#include "render/text.h"

#include "engine/error.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace mdmp::render {

namespace {

std::vector<uint32_t> decode_utf8(const std::string & s) {
    std::vector<uint32_t> out;
    for (size_t i = 0; i < s.size();) {
        const unsigned char c = static_cast<unsigned char>(s[i]);
        int n = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
        if (n == 0 || i + size_t(n) > s.size()) {
            out.push_back(0xFFFD);
            ++i;
            continue;
        }
        uint32_t cp = n == 1 ? c : n == 2 ? (c & 0x1F) : n == 3 ? (c & 0x0F) : (c & 0x07);
        for (int k = 1; k < n; ++k) cp = (cp << 6) | (static_cast<unsigned char>(s[i + size_t(k)]) & 0x3F);
        out.push_back(cp);
        i += size_t(n);
    }
    return out;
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

const text_renderer::glyph & text_renderer::get(uint32_t cp, int size_px) {
    const auto key = std::make_pair(cp, size_px);
    auto it = cache_.find(key);
    if (it != cache_.end()) return it->second;
    if (ft_->size != size_px) {
        FT_Set_Pixel_Sizes(ft_->face, 0, FT_UInt(size_px));
        ft_->size = size_px;
    }
    glyph g;
    if (FT_Load_Char(ft_->face, cp, FT_LOAD_RENDER) == 0) {
        const FT_GlyphSlot s = ft_->face->glyph;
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

int text_renderer::measure(const std::string & utf8, int size_px) {
    int w = 0;
    for (uint32_t cp : decode_utf8(utf8)) w += get(cp, size_px).advance;
    return w;
}

void text_renderer::draw(cv::Mat & img, const std::vector<text_overlay> & texts) {
    CV_Assert(img.type() == CV_8UC3);
    for (const text_overlay & t : texts) {
        if (t.text.empty()) continue;
        const int size = t.size_px > 0 ? int(std::lround(t.size_px)) : std::max(9, img.rows / 30);
        const int margin = std::max(4, size / 2), line_h = int(std::lround(std::max(float(size), img.rows / 28.0f) * 1.5f));
        const int w = measure(t.text, size);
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
        if (t.box[3] > 0) {
            const int pad = std::max(2, size / 4);
            for (int py = baseline - size - pad; py < baseline + int(0.3f * size) + pad; ++py)
                for (int px = x - pad; px < x + w + pad; ++px) blend(px, py, t.box, t.box[3]);
        }
        int pen = x;
        for (uint32_t cp : decode_utf8(t.text)) {
            const glyph & g = get(cp, size);
            for (int gy = 0; gy < g.h; ++gy)
                for (int gx = 0; gx < g.w; ++gx) {
                    const uint8_t a = g.alpha[size_t(gy) * size_t(g.w) + size_t(gx)];
                    if (a) blend(pen + g.left + gx, baseline - g.top + gy, t.color, t.color[3] * float(a) / 255.0f);
                }
            pen += g.advance;
        }
    }
}

} // namespace mdmp::render
