// The PNG encoder (render/png-encoder.h): lossless round trips through OpenCV's decoder.
#include "render/png-encoder.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <string>
#include <vector>

using namespace mdmp;
using namespace mdmp::render;

TEST(RenderPng, EncoderRoundTripsExactly) {
    png_encoder enc;
    cv::RNG rng(7);
    for (auto [w, h] : {std::pair{1, 1}, std::pair{37, 23}, std::pair{160, 90}}) {
        cv::Mat noise(h, w, CV_8UC3), smooth(h, w, CV_8UC3);
        rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) smooth.at<cv::Vec3b>(y, x) = {uint8_t(x * 3), uint8_t(y * 2), uint8_t(200)};
        for (const cv::Mat & img : {noise, smooth}) {
            std::string png;
            enc.encode(img, png);
            const cv::Mat back = cv::imdecode(std::vector<uint8_t>(png.begin(), png.end()), cv::IMREAD_UNCHANGED);
            ASSERT_EQ(back.type(), CV_8UC3) << w << "x" << h << " (" << png_encoder::method() << ")";
            ASSERT_EQ(back.size(), img.size());
            EXPECT_EQ(cv::norm(back, img, cv::NORM_INF), 0.0) << w << "x" << h;
        }
    }
}
