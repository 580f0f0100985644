#include "app/progress.h"

#include <gtest/gtest.h>

using namespace mdmp;

TEST(Progress, EtaText) {
    EXPECT_EQ(eta_text(10, 0.5), "ETA 10s");      // half done in 10 s: 10 s to go
    EXPECT_EQ(eta_text(60, 0.25), "ETA 3m00s");
    EXPECT_EQ(eta_text(3720, 0.5), "ETA 1h02m");
    EXPECT_EQ(eta_text(5, 0), "ETA --");
    EXPECT_EQ(eta_text(5, 1), "done");
}
