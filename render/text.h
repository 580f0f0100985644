// Text overlays rasterised with FreeType (DejaVu Sans) and blended into the read-back image on the CPU,
// so the same pixels come out of every GL driver.
//
//   text_renderer t("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf");   // throws mdmp::error
//   t.draw(bgr_image, scene.texts);                                        // cv::Mat CV_8UC3, top row first
#pragma once
#include "render/scene.h"

#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

namespace cv { class Mat; }

namespace mdmp::render {

std::string default_font_path(); // $MDMP_FONT, else DejaVu Sans from fonts-dejavu-core

class text_renderer {
public:
    explicit text_renderer(const std::string & font_path);
    ~text_renderer();
    text_renderer(const text_renderer &) = delete;
    text_renderer & operator=(const text_renderer &) = delete;

    void draw(cv::Mat & bgr, const std::vector<text_overlay> & texts);
    // Width in pixels of a line at a pixel size (spans of bold text as drawn).
    int measure(const std::string & utf8, int size_px, const std::vector<text_span> & spans = {});

private:
    struct glyph {
        int w = 0, h = 0, left = 0, top = 0, advance = 0;
        std::vector<uint8_t> alpha;
    };
    const glyph & get(uint32_t codepoint, int size_px, bool bold);

    struct ft;
    std::unique_ptr<ft> ft_;
    std::map<std::tuple<uint32_t, int, bool>, glyph> cache_;
};

} // namespace mdmp::render
