#include "render/plot.h"
#include "engine/core/error.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>

using namespace mdmp::render;

TEST(Plot, NiceTicks) {
    EXPECT_EQ(nice_ticks(0, 10, 5), (std::vector<double>{0, 2, 4, 6, 8, 10}));
    EXPECT_EQ(nice_ticks(0, 4200, 6), (std::vector<double>{0, 1000, 2000, 3000, 4000}));
    EXPECT_EQ(nice_ticks(0.5, 5.5, 8), (std::vector<double>{1, 2, 3, 4, 5}));
    const auto t = nice_ticks(0, 1, 6);
    ASSERT_EQ(t.size(), 6u); // 0, 0.2, ... 1
    EXPECT_NEAR(t[3], 0.6, 1e-12);
}

// The PNG decodes to the requested size and the series is drawn in its colour; a gap (NaN) is left open.
TEST(Plot, DrawsTheSeries) {
    plot_spec p{.title = "test", .x_label = "x", .y_label = "y", .width = 400, .height = 300};
    p.series.push_back({.label = "red line", .x = {0, 1, 2, 3}, .y = {0, 1, NAN, 3}, .color = {1, 0, 0, 1}});
    const std::string png = plot_png(p);
    const cv::Mat img = cv::imdecode(cv::Mat(1, int(png.size()), CV_8UC1, const_cast<char *>(png.data())), cv::IMREAD_COLOR);
    ASSERT_EQ(img.cols, 400);
    ASSERT_EQ(img.rows, 300);
    int red = 0;
    for (int y = 0; y < img.rows; ++y)
        for (int x = 0; x < img.cols; ++x) {
            const cv::Vec3b c = img.at<cv::Vec3b>(y, x);
            red += c[2] > 200 && c[1] < 60 && c[0] < 60;
        }
    EXPECT_GT(red, 100);
    plot_spec empty{.title = "nothing"};
    empty.series.push_back({.label = "all NaN", .x = {0, 1}, .y = {NAN, NAN}});
    EXPECT_THROW(plot_png(empty), mdmp::error);
}
