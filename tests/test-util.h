#pragma once
#include "engine/formats/safetensors.h"
#include "engine/network/gemm-backend.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace mdmp::test {

// MDMP_TEST_GEMM=openblas|onednn[:bf16] runs every engine test on that GEMM backend (tests/CMakeLists.txt
// registers the parity tests once more with onednn). Read by the tests only, once, before any test runs.
inline bool apply_test_gemm_env() {
    const char * e = std::getenv("MDMP_TEST_GEMM");
    if (!e || !*e) return false;
    const std::string s = e;
    const size_t colon = s.find(':');
    set_default_gemm_options(parse_gemm_options(s.substr(0, colon), colon == std::string::npos ? "fp32" : s.substr(colon + 1), "MDMP_TEST_GEMM"));
    return true;
}
inline const bool test_gemm_env_applied = apply_test_gemm_env();

inline std::string fixture(const std::string & name) { return std::string(MDMP_FIXTURES_DIR) + "/" + name; }

inline float max_abs_diff(const float * a, const float * b, size_t n) {
    float m = 0;
    for (size_t i = 0; i < n; ++i) {
        const float d = std::fabs(a[i] - b[i]);
        if (!(d <= m)) m = d; // NaN propagates as a failure
    }
    return m;
}

inline float max_abs(const float * a, size_t n) {
    float m = 0;
    for (size_t i = 0; i < n; ++i) m = std::max(m, std::fabs(a[i]));
    return m;
}

// A scratch directory removed at the end of the test.
struct temp_dir {
    std::filesystem::path path;
    temp_dir() {
        char tmpl[] = "/tmp/mdmp-test-XXXXXX";
        path = mkdtemp(tmpl);
    }
    ~temp_dir() { std::filesystem::remove_all(path); }
    std::string file(const std::string & name) const { return (path / name).string(); }
};

inline void write_bytes(const std::string & path, const std::string & bytes) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), std::streamsize(bytes.size()));
}

inline std::string read_bytes(const std::string & path) {
    std::ifstream f(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

} // namespace mdmp::test

#include <map>

namespace mdmp::test {

using raw_tensor = tensor_blob;

inline std::map<std::string, raw_tensor> read_raw(const safetensors_file & f) {
    std::map<std::string, raw_tensor> out;
    for (const auto & [name, t] : f.tensors()) out[name] = raw_tensor{t.type, t.shape, std::string(static_cast<const char *>(t.data), t.nbytes)};
    return out;
}

inline raw_tensor f32_tensor(const std::vector<int64_t> & shape, const std::vector<float> & v) { return f32_blob(shape, v); }

// Expects `fn` to throw mdmp::error whose message contains every fragment.
template <typename Fn>
void expect_error(Fn && fn, const std::vector<std::string> & fragments) {
    try {
        fn();
        ADD_FAILURE() << "expected an error containing '" << fragments.front() << "'";
    } catch (const std::exception & e) {
        const std::string msg = e.what();
        for (const auto & f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "message: " << msg << "\nmissing: " << f;
        EXPECT_EQ(msg.find('\n'), std::string::npos) << "error must be one line: " << msg;
    }
}

} // namespace mdmp::test

#ifdef MDMP_FUZZ_REGRESSIONS_DIR
#include "engine/core/error.h"

namespace mdmp::test {

// The inputs the fuzzers found crashing (tests/fuzz/regressions/TARGET/, one file each, named after what
// they broke), each handed to `parse`: it must return or throw mdmp::error, as for every input.
template <typename Fn>
void replay_fuzz_regressions(const std::string & target, Fn && parse) {
    const std::filesystem::path dir = std::filesystem::path(MDMP_FUZZ_REGRESSIONS_DIR) / target;
    int n = 0;
    for (const auto & e : std::filesystem::directory_iterator(dir)) {
        ++n;
        SCOPED_TRACE(e.path().string());
        try {
            parse(read_bytes(e.path().string()), e.path().filename().string());
        } catch (const mdmp::error &) {
        } catch (const std::exception & x) {
            ADD_FAILURE() << e.path() << ": " << x.what() << " (not an mdmp::error)";
        }
    }
    EXPECT_GT(n, 0) << dir << " has no files";
}

} // namespace mdmp::test
#endif
