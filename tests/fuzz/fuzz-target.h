// One libFuzzer entry point per parser (docs/testing.md, "Fuzzing"). A parser may reject its input
// only with mdmp::error, the one-line error the command prints; any other exception escapes the
// target and libFuzzer reports it as a crash, as it does a sanitizer report, a hang or an allocation
// beyond -malloc_limit_mb.
#pragma once
#include "engine/core/error.h"

#include <cstddef>
#include <cstdint>
#include <string>

#define MDMP_FUZZ_TARGET(body)                                                           \
    extern "C" int LLVMFuzzerTestOneInput(const uint8_t * data, size_t size) {           \
        const std::string input(reinterpret_cast<const char *>(data), size);             \
        try {                                                                            \
            body(input);                                                                 \
        } catch (const mdmp::error &) {                                                  \
        }                                                                                \
        return 0;                                                                        \
    }
