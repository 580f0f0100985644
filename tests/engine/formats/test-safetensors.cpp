#include "engine/formats/safetensors.h"
#include "tests/test-util.h"

using namespace mdmp;
using namespace mdmp::test;

TEST(Safetensors, ReadsTensorsAndMetadata) {
    temp_dir d;
    write_safetensors(d.file("a.safetensors"), {{"w", f32_tensor({2, 3}, {1, 2, 3, 4, 5, 6})}, {"b", f32_tensor({3}, {7, 8, 9})}},
                      {{"k", "v"}});
    safetensors_file f(d.file("a.safetensors"));
    EXPECT_EQ(f.metadata().at("k"), "v");
    auto w = f.f32("w", {2, 3});
    ASSERT_EQ(w.size(), 6u);
    EXPECT_EQ(w[4], 5.0f);
    EXPECT_EQ(f.f32("b")[2], 9.0f);
    expect_error([&] { f.f32("w", {3, 2}); }, {"a.safetensors", "'w'", "expected [3, 2]", "got [2, 3]"});
    expect_error([&] { f.get("nope"); }, {"a.safetensors", "missing tensor 'nope'"});
}

TEST(Safetensors, RejectsDamagedFiles) {
    temp_dir d;
    write_safetensors(d.file("good.safetensors"), {{"w", f32_tensor({4}, {1, 2, 3, 4})}}, {});
    const std::string good = read_bytes(d.file("good.safetensors"));

    expect_error([&] { safetensors_file f(d.file("absent.safetensors")); }, {"absent.safetensors", "cannot open"});

    write_bytes(d.file("short.safetensors"), good.substr(0, 5));
    expect_error([&] { safetensors_file f(d.file("short.safetensors")); }, {"short.safetensors", "truncated"});

    write_bytes(d.file("cut.safetensors"), good.substr(0, good.size() - 4));
    expect_error([&] { safetensors_file f(d.file("cut.safetensors")); }, {"cut.safetensors", "'w'", "outside"});

    std::string bad = good;
    bad[9] = '#'; // break the JSON
    write_bytes(d.file("json.safetensors"), bad);
    expect_error([&] { safetensors_file f(d.file("json.safetensors")); }, {"json.safetensors", "not valid JSON"});

    write_bytes(d.file("len.safetensors"), std::string("\xff\xff\xff\xff\x00\x00\x00\x00", 8) + "{}");
    expect_error([&] { safetensors_file f(d.file("len.safetensors")); }, {"len.safetensors", "header length"});

    std::string c64 = good;
    c64.replace(c64.find("F32"), 3, "C64");
    write_bytes(d.file("dtype.safetensors"), c64);
    expect_error([&] { safetensors_file f(d.file("dtype.safetensors")); }, {"dtype.safetensors", "'w'", "unsupported dtype C64"});

    write_safetensors(d.file("size.safetensors"), {{"w", raw_tensor{dtype::f32, {3}, std::string(8, '\0')}}}, {});
    expect_error([&] { safetensors_file f(d.file("size.safetensors")); }, {"size.safetensors", "'w'", "do not match shape"});

    write_safetensors(d.file("f64.safetensors"), {{"w", raw_tensor{dtype::f64, {1}, std::string(8, '\0')}}}, {});
    safetensors_file f(d.file("f64.safetensors"));
    expect_error([&] { f.f32("w"); }, {"f64.safetensors", "'w'", "dtype F64, expected F32"});
}

// Resource limits: a shape whose element count overflows (2^32 * 2^32) is not taken for an empty tensor.
TEST(Safetensors, OverflowingShapesAreRefused) {
    temp_dir d;
    const auto file = [&](const std::string & name, const std::string & shape) {
        std::string h = R"({"t": {"dtype": "F32", "shape": )" + shape + R"(, "data_offsets": [0, 0]}})";
        h.append((8 - h.size() % 8) % 8, ' ');
        std::string len(8, '\0');
        for (int i = 0; i < 8; ++i) len[size_t(i)] = char((h.size() >> (8 * i)) & 0xff);
        write_bytes(d.file(name), len + h);
        return d.file(name);
    };
    expect_error([&] { safetensors_file f(file("wrap.safetensors", "[4294967296, 4294967296]")); }, {"wrap.safetensors", "'t'", "do not match shape"});
    std::string many = "[1";
    for (int i = 0; i < 40; ++i) many += ", 1";
    expect_error([&] { safetensors_file f(file("dims.safetensors", many + "]")); }, {"dims.safetensors", "'t'", "more than 32 dimensions"});
    safetensors_file empty(file("empty.safetensors", "[0, 4294967296]"));
    EXPECT_EQ(empty.get("t").numel(), 0);
}

// Inputs fuzz_safetensors found crashing (tests/fuzz/regressions/safetensors/): an empty I64 tensor read
// with memcpy from a null pointer, and an empty F32 tensor at an unaligned offset whose aligned copy was
// null (UBSan).
TEST(Safetensors, FuzzRegressions) {
    replay_fuzz_regressions("safetensors", [](const std::string & bytes, const std::string & name) {
        const safetensors_file f(std::span<const uint8_t>(reinterpret_cast<const uint8_t *>(bytes.data()), bytes.size()), name);
        for (const auto & [n, t] : f.tensors()) {
            if (t.type == dtype::i64 || t.type == dtype::i32) {
                EXPECT_EQ(f.i64(n).size(), size_t(t.numel()));
            }
        }
    });
}
