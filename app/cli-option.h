// Splits one "--key value" / "--key=value" / "--flag" argument; shared by the mdmp commands.
#pragma once
#include "engine/core/error.h"

#include <algorithm>
#include <string>
#include <vector>

namespace mdmp {

// argv[i] starts with "--". Advances i past a separate value. Flags (in `flags`) take no value.
inline void split_option(int argc, char ** argv, int & i, const std::vector<std::string> & flags, std::string & key, std::string & val) {
    key = std::string(argv[i]).substr(2);
    val.clear();
    const size_t eq = key.find('=');
    if (eq != std::string::npos) {
        val = key.substr(eq + 1);
        key = key.substr(0, eq);
    } else if (std::find(flags.begin(), flags.end(), key) == flags.end()) {
        if (i + 1 >= argc) fail("option --%s needs a value", key.c_str());
        val = argv[++i];
    }
}

} // namespace mdmp
