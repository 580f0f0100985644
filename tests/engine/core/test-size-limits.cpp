// engine/core/size-limits.h: products of sizes read from files, without overflow.
#include "engine/core/size-limits.h"

#include <gtest/gtest.h>

#include <vector>

using namespace mdmp::limits;

TEST(SizeLimits, CheckedProducts) {
    EXPECT_EQ(checked_mul(3, 4), 12);
    EXPECT_EQ(checked_mul(0, INT64_MAX), 0);
    EXPECT_FALSE(checked_mul(int64_t(1) << 32, int64_t(1) << 31));
    EXPECT_FALSE(checked_mul(-1, 2));
    const std::vector<int64_t> ok{2, 3, 4}, wraps{int64_t(1) << 31, int64_t(1) << 31, 4}, negative{2, -3}, zero{0, int64_t(1) << 62, 8};
    EXPECT_EQ(checked_numel(ok), 24);
    EXPECT_FALSE(checked_numel(wraps));
    EXPECT_FALSE(checked_numel(negative));
    EXPECT_EQ(checked_numel(zero), 0);
    EXPECT_EQ(checked_numel(std::vector<int64_t>{}), 1);
}
