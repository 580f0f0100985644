#include "render/png-reader.h"

#include <png.h>

#include <cstring>

namespace mdmp::render {

std::vector<uint8_t> read_png_rgba(const std::string & path, int width, int height) {
    png_image img;
    std::memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&img, path.c_str())) return {};
    if (int(img.width) != width || int(img.height) != height) {
        png_image_free(&img);
        return {};
    }
    img.format = PNG_FORMAT_RGBA;
    std::vector<uint8_t> rgba(PNG_IMAGE_SIZE(img));
    if (!png_image_finish_read(&img, nullptr, rgba.data(), 0, nullptr)) {
        png_image_free(&img);
        return {};
    }
    return rgba;
}

} // namespace mdmp::render
