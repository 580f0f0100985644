#include "engine/formats/npz.h"
#include "tests/test-util.h"

using namespace mdmp;
using namespace mdmp::test;

TEST(Npz, RoundTripArraysScalarsAndUnicode) {
    temp_dir d;
    npz_writer w;
    w.add_f32("a", {2, 3}, {1, 2, 3, 4, 5, 6});
    w.add_i64("n", -42);
    w.add_f32_scalar("s", 2.5f);
    w.add_string("t", "walk → turn, ünïcode");
    w.add_string("empty", "");
    w.write(d.file("x.npz"));
    npz_file z(d.file("x.npz"));
    EXPECT_EQ(z.f32("a", {2, 3}), (std::vector<float>{1, 2, 3, 4, 5, 6}));
    EXPECT_EQ(z.i64("n"), -42);
    EXPECT_EQ(z.scalar("s"), 2.5f);
    EXPECT_EQ(z.string("t"), "walk → turn, ünïcode");
    EXPECT_EQ(z.string("empty"), "");
    expect_error([&] { z.f32("a", {3, 2}); }, {"x.npz", "'a'", "expected [3, 2]"});
    expect_error([&] { z.raw("zz"); }, {"x.npz", "missing array 'zz'"});
}

TEST(Npz, DamagedArchivesAreRefused) {
    temp_dir d;
    npz_writer w;
    w.add_f32("a", {4}, {1, 2, 3, 4});
    w.write(d.file("x.npz"));
    const std::string good = read_bytes(d.file("x.npz"));
    write_bytes(d.file("cut.npz"), good.substr(0, good.size() - 30));
    expect_error([&] { npz_file z(d.file("cut.npz")); }, {"cut.npz"});
    write_bytes(d.file("junk.npz"), std::string(100, 'x'));
    expect_error([&] { npz_file z(d.file("junk.npz")); }, {"junk.npz", "not an .npz"});
    expect_error([&] { npz_file z(d.file("none.npz")); }, {"none.npz", "cannot open"});
}
