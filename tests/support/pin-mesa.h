// For LeakSanitizer in tests that make GL contexts: Mesa unloads its driver at eglTerminate, after which
// the driver's own small leaks are reported from "<unknown module>" (or from whatever library is mapped
// there later), which no suppression can name. Keeping the driver libraries loaded (RTLD_NODELETE)
// keeps those frames attributable and out of the way; leaks in our code are still reported.
#pragma once
#include <dlfcn.h>

namespace mdmp::test {

inline const bool mesa_pinned = [] {
    for (const char * lib : {"libEGL_mesa.so.0", "libglapi.so.0", "/usr/lib/x86_64-linux-gnu/dri/swrast_dri.so"})
        dlopen(lib, RTLD_NOW | RTLD_GLOBAL | RTLD_NODELETE);
    return true;
}();

} // namespace mdmp::test
