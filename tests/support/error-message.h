// What a call throws as mdmp::error, for tests that check the message a bad input gets.
#pragma once
#include "engine/core/error.h"

#include <string>

namespace mdmp::test {

// The message of the mdmp::error that fn throws, "(no error)" when it throws nothing.
template <class Fn>
std::string error_message(Fn && fn) {
    try {
        fn();
    } catch (const mdmp::error & e) {
        return e.what();
    }
    return "(no error)";
}

} // namespace mdmp::test
