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

// Resource limits: a member whose directory entry claims 4 GiB inflated from a few bytes is refused
// before the buffer is allocated; a float scalar read as an integer must be one.
TEST(Npz, InflatedSizeIsBoundedByTheCompressedSize) {
    temp_dir d;
    npz_writer w;
    w.add_f32("a", {4}, {1, 2, 3, 4});
    w.write(d.file("x.npz"));
    std::string b = read_bytes(d.file("x.npz"));
    const size_t cd = b.find("PK\x01\x02");
    ASSERT_NE(cd, std::string::npos);
    b[cd + 10] = 8; // method: deflate
    for (int k = 0; k < 4; ++k) b[cd + 24 + size_t(k)] = char(0xFF); // uncompressed size 0xFFFFFFFF
    write_bytes(d.file("bomb.npz"), b);
    expect_error([&] { npz_file z(d.file("bomb.npz")); }, {"bomb.npz", "'a'", "declares 4294967295 bytes inflated from"});
}

TEST(Npz, IntegerScalarsMustBeIntegers) {
    temp_dir d;
    npz_writer w;
    w.add_f32_scalar("nan", std::nanf(""));
    w.add_f32_scalar("huge", 1e30f);
    w.add_f32_scalar("half", 2.5f);
    w.add_f32_scalar("two", 2.0f);
    w.write(d.file("s.npz"));
    npz_file z(d.file("s.npz"));
    EXPECT_EQ(z.i64("two"), 2);
    for (const char * n : {"nan", "huge", "half"}) expect_error([&] { z.i64(n); }, {"s.npz", n, "should be an integer"});
}
