// Text overlays: FreeType glyphs (DejaVu Sans), one layout shared by two compositors.
//
//   glyph_cache     a FreeType face and its rasterised glyphs, keyed by (code point, pixel size, bold)
//   layout_text     overlays -> quads in image pixels (boxes and glyphs, in drawing order)
//   text_renderer   blends the quads into a BGR image on the CPU (the reference for the GL path)
//   text_layer      (render/text-layer.h) draws the same quads in GL from a glyph atlas
//
//   text_renderer t(default_font_path());          // throws mdmp::error
//   t.draw(bgr_image, scene.texts);                 // cv::Mat CV_8UC3, top row first
#pragma once
#include "render/scene.h"

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

namespace cv { class Mat; }

namespace mdmp::render {

std::string default_font_path(); // $MDMP_FONT, else DejaVu Sans from fonts-dejavu-core

// One rasterised glyph: 8-bit coverage, w*h, top row first; placed at (pen + left, baseline - top).
struct glyph_bitmap {
    int w = 0, h = 0, left = 0, top = 0, advance = 0;
    std::vector<uint8_t> alpha;
};

class glyph_cache {
public:
    explicit glyph_cache(const std::string & font_path); // throws mdmp::error naming the font
    ~glyph_cache();
    glyph_cache(const glyph_cache &) = delete;
    glyph_cache & operator=(const glyph_cache &) = delete;

    // Stable reference (the cache never evicts); an empty glyph when the font lacks the code point.
    const glyph_bitmap & get(uint32_t codepoint, int size_px, bool bold);
    // Width in pixels of a line at a pixel size (spans of bold text as drawn).
    int measure(const std::string & utf8, int size_px, const std::vector<text_span> & spans = {});

private:
    struct ft;
    std::unique_ptr<ft> ft_;
    std::map<std::tuple<uint32_t, int, bool>, glyph_bitmap> cache_;
};

// A rectangle of pixels [x, x + w) x [y, y + h) in image coordinates (row 0 at the top), blended in order
// with straight alpha: dst += (color - dst) * color[3] * coverage. glyph == nullptr: a solid box
// (coverage 1); else the glyph's coverage, one texel per pixel (w, h are the glyph's).
struct text_quad {
    int x = 0, y = 0, w = 0, h = 0;
    rgba color{};
    const glyph_bitmap * glyph = nullptr;
};

// Every overlay's box, span boxes, then glyphs, in drawing order, for an image of width x height.
// Quads may reach outside the image; the compositors clip.
std::vector<text_quad> layout_text(const std::vector<text_overlay> & texts, int width, int height, glyph_cache & glyphs);

class text_renderer {
public:
    explicit text_renderer(const std::string & font_path);

    void draw(cv::Mat & bgr, const std::vector<text_overlay> & texts);
    int measure(const std::string & utf8, int size_px, const std::vector<text_span> & spans = {}) {
        return glyphs_.measure(utf8, size_px, spans);
    }

private:
    glyph_cache glyphs_;
};

} // namespace mdmp::render
