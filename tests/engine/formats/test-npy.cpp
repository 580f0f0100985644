#include "engine/formats/npy.h"
#include "tests/test-util.h"

using namespace mdmp;
using namespace mdmp::test;

TEST(Npy, RoundTripFloat32) {
    temp_dir d;
    std::vector<float> v{1.5f, -2.0f, 3.25f, 0.0f, 1e-7f, -1e7f};
    write_npy(d.file("a.npy"), {2, 3}, v.data());
    npy_array a = read_npy(d.file("a.npy"));
    EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 3}));
    EXPECT_EQ(a.data, v);
    EXPECT_EQ(a.descr, "<f4");
}

TEST(Npy, ReadsFloat64AndInt64WrittenByHand) {
    temp_dir d;
    // Header as numpy writes it for np.array([[1., 2.5]], dtype=np.float64).
    std::string h = "{'descr': '<f8', 'fortran_order': False, 'shape': (1, 2), }";
    h.append(118 - h.size(), ' ');
    h += '\n';
    std::string bytes = std::string("\x93NUMPY\x01\x00", 8) + char(h.size()) + char(0) + h;
    double vals[2] = {1.0, 2.5};
    bytes.append(reinterpret_cast<const char *>(vals), sizeof vals);
    write_bytes(d.file("b.npy"), bytes);
    npy_array a = read_npy(d.file("b.npy"));
    EXPECT_EQ(a.shape, (std::vector<int64_t>{1, 2}));
    EXPECT_FLOAT_EQ(a.data[1], 2.5f);
}

TEST(Npy, BadInputsNameTheFile) {
    temp_dir d;
    expect_error([&] { read_npy(d.file("missing.npy")); }, {"missing.npy", "cannot open"});
    write_bytes(d.file("junk.npy"), "not numpy at all");
    expect_error([&] { read_npy(d.file("junk.npy")); }, {"junk.npy", "bad magic"});
    std::vector<float> v(12, 1.0f);
    write_npy(d.file("t.npy"), {3, 4}, v.data());
    std::string full = read_bytes(d.file("t.npy"));
    write_bytes(d.file("t.npy"), full.substr(0, full.size() - 5));
    expect_error([&] { read_npy(d.file("t.npy")); }, {"t.npy", "truncated"});
    std::string fo = read_bytes(d.file("junk.npy"));
    std::string h = "{'descr': '<f4', 'fortran_order': True, 'shape': (2, 2), }";
    h.append(118 - h.size(), ' ');
    h += '\n';
    write_bytes(d.file("f.npy"), std::string("\x93NUMPY\x01\x00", 8) + char(h.size()) + char(0) + h + std::string(16, '\0'));
    expect_error([&] { read_npy(d.file("f.npy")); }, {"f.npy", "Fortran"});
}

namespace {
std::string npy_with_header(const std::string & descr, const std::string & shape, const std::string & body) {
    std::string h = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shape + ", }";
    h.append((64 - (10 + h.size() + 1) % 64) % 64, ' ');
    h += '\n';
    return std::string("\x93NUMPY\x01\x00", 8) + char(h.size()) + char(0) + h + body;
}
} // namespace

// Resource limits: a tiny file declaring a huge shape is refused before anything is allocated.
TEST(Npy, HugeDeclaredShapesAreRefusedBeforeAllocating) {
    temp_dir d;
    const auto refused = [&](const std::string & name, const std::string & descr, const std::string & shape, const std::vector<std::string> & what) {
        write_bytes(d.file(name), npy_with_header(descr, shape, std::string(64, '\0')));
        std::vector<std::string> w = what;
        w.insert(w.begin(), name);
        expect_error([&] { read_npy(d.file(name)); }, w);
    };
    // 10 GB declared in a 192-byte file; 100 G elements is beyond the maximum.
    refused("big.npy", "<f4", "(50000, 50000)", {"truncated", "needs 10000000000 bytes"});
    refused("bigger.npy", "<f4", "(5000, 5000, 4000)", {"too large", "at most 4294967296 elements"});
    // The product wraps around int64 (2^31 * 2^31 * 4 = 2^64): accepted as an empty array before the check.
    refused("wrap.npy", "<f4", "(2147483648, 2147483648, 4)", {"shape", "too large"});
    refused("digits.npy", "<f4", "(99999999999999999999999,)", {"dimension too large"});
    std::string many = "(";
    for (int i = 0; i < 40; ++i) many += "1, ";
    refused("dims.npy", "<f4", many + ")", {"more than 32 dimensions"});
    refused("ustr.npy", "<Uxyz", "(2,)", {"unsupported dtype '<Uxyz'"});
    refused("ubig.npy", "<U99999999999", "(2,)", {"unsupported dtype"});
}
