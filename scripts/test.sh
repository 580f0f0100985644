#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (docs/testing.md): the Release suite (C++ golden
# tests, full-size PyTorch parity, Python tool tests, fault injection), the C++ suite again under
# AddressSanitizer + UBSan, the threaded tests under ThreadSanitizer, and every parser's fuzzer for 30 s.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh

jobs=$(nproc)
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$jobs"
ctest --test-dir build --output-on-failure -j "$jobs"

# Sanitizers: the engine's own tests; the full-size and Python tests exercise the same code paths and
# would only be slow here.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMDMP_SANITIZE=ON -DMDMP_BUILD_BENCH=OFF
cmake --build build-asan -j "$jobs"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j "$jobs" -E "fullsize|FullSize|python_tools"

# ThreadSanitizer: only the tests of the code that runs threads (one executable, nothing else built).
# OpenBLAS's and Mesa's threads are not instrumented: they stay in the calling thread.
cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMDMP_TSAN=ON -DMDMP_BUILD_BENCH=OFF
cmake --build build-tsan -j "$jobs" --target mdmp_tsan_tests
TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/tests/tsan-suppressions.txt OPENBLAS_NUM_THREADS=1 LP_NUM_THREADS=0 \
  build-tsan/tests/mdmp_tsan_tests

# Fuzzing: every parser of a user file under libFuzzer (clang, ASan + UBSan), 30 s per target; the
# longer offline run is in docs/testing.md.
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DMDMP_FUZZ=ON -DMDMP_BUILD_TESTS=OFF -DMDMP_BUILD_BENCH=OFF -DMDMP_BUILD_VIEWER=OFF
cmake --build build-fuzz -j "$jobs" --target fuzz_all
bash tests/fuzz/run-fuzzers.sh build-fuzz -time 30
