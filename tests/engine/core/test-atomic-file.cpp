// Atomic writes (engine/core/atomic-file.h): the final name appears only with the complete bytes, a failed
// write leaves the previous file as it was and no temporary behind; check_writable names the path.
#include "engine/core/atomic-file.h"
#include "tests/test-util.h"

#include <filesystem>
#include <sys/stat.h>
#include <unistd.h>

using namespace mdmp;
using namespace mdmp::test;
namespace fs = std::filesystem;

namespace {

int entries(const fs::path & dir) {
    int n = 0;
    for ([[maybe_unused]] const auto & e : fs::directory_iterator(dir)) ++n;
    return n;
}

// Root ignores permission bits: the read-only cases cannot fail there.
bool permissions_apply() { return ::geteuid() != 0; }

} // namespace

TEST(AtomicFile, WritesTheBytesUnderTheFinalNameOnly) {
    temp_dir d;
    const std::string path = d.file("out.bin");
    std::string bytes(100000, '\0');
    for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = char(i * 7 + 3);
    write_file_atomically(path, bytes);
    EXPECT_EQ(read_bytes(path), bytes);
    EXPECT_EQ(entries(d.path), 1) << "no temporary left beside the file";
    // Replacing keeps one file, with the new content (also when shorter).
    write_file_atomically(path, "short");
    EXPECT_EQ(read_bytes(path), "short");
    EXPECT_EQ(entries(d.path), 1);
    write_file_atomically(path, "");
    EXPECT_TRUE(fs::exists(path));
    EXPECT_EQ(fs::file_size(path), 0u);
}

TEST(AtomicFile, AFailedWriteLeavesThePreviousFileIntact) {
    temp_dir d;
    // A full disk: the temporary is linked to /dev/full, which fails every write with ENOSPC.
    const std::string path = d.file("results.npz");
    write_bytes(path, "previous");
    if (fs::exists("/dev/full")) {
        fs::create_symlink("/dev/full", path + ".tmp-" + std::to_string(::getpid()));
        expect_error([&] { write_file_atomically(path, std::string(1 << 16, 'a')); }, {path, "write failed"});
        EXPECT_EQ(read_bytes(path), "previous");
        EXPECT_EQ(entries(d.path), 1) << "the temporary is removed";
    }
    // A target that is a directory: the bytes are written, the rename fails, the temporary is removed.
    const std::string dir_target = d.file("a-dir");
    fs::create_directory(dir_target);
    write_bytes(d.file("a-dir/keep"), "x");
    expect_error([&] { write_file_atomically(dir_target, "bytes"); }, {dir_target, "cannot rename the finished file into place"});
    EXPECT_TRUE(fs::is_directory(dir_target));
    EXPECT_EQ(read_bytes(d.file("a-dir/keep")), "x");
    EXPECT_EQ(entries(d.path), 2) << "no temporary left behind";
    // A folder where nothing can be created (not for root, whom permissions do not stop).
    if (!permissions_apply()) return;
    fs::permissions(d.path, fs::perms::owner_read | fs::perms::owner_exec);
    expect_error([&] { write_file_atomically(path, "new content"); }, {path, "cannot open for writing"});
    fs::permissions(d.path, fs::perms::owner_all);
    EXPECT_EQ(read_bytes(path), "previous");
}

TEST(AtomicFile, CheckWritableNamesThePathAndLeavesNothing) {
    temp_dir d;
    check_writable(d.file("video.mp4"));
    EXPECT_EQ(entries(d.path), 0) << "the probe is removed";
    expect_error([&] { check_writable(d.file("missing-dir/x.png")); }, {d.file("missing-dir/x.png"), "cannot write here", "No such file"});
    write_bytes(d.file("plain"), "x"); // a file where a folder is expected: fails for root too
    expect_error([&] { check_writable(d.file("plain/x.png")); }, {d.file("plain/x.png"), "cannot write here", "Not a directory"});
    if (!permissions_apply()) return; // root: a read-only folder is writable (the rest was checked)
    const std::string ro = d.file("ro");
    fs::create_directory(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
    expect_error([&] { check_writable(ro + "/frame.png"); }, {ro + "/frame.png", "cannot write here", "Permission denied"});
    fs::permissions(ro, fs::perms::owner_all);
    EXPECT_EQ(entries(ro), 0);
}

// What a killed run leaves under temporary names is removed; files of running processes and others stay.
TEST(AtomicFile, StaleTemporariesOfDeadProcessesAreRemoved) {
    temp_dir d;
    const std::string mine = std::to_string(::getpid());
    for (const char * n : {"frame_00003.png.tmp-999999999", ".v.tmp-999999999.mp4", "keep.tmp-notapid", "results.npz"}) write_bytes(d.file(n), "x");
    write_bytes(d.file("frame_00004.png.tmp-" + mine), "x");
    write_bytes(d.file(".w.tmp-" + mine + ".mp4"), "x");
    EXPECT_EQ(remove_stale_temporaries(d.path.string()), 2);
    EXPECT_FALSE(fs::exists(d.file("frame_00003.png.tmp-999999999")));
    EXPECT_FALSE(fs::exists(d.file(".v.tmp-999999999.mp4")));
    EXPECT_EQ(entries(d.path), 4);
    EXPECT_EQ(remove_stale_temporaries(d.file("no-such-folder")), 0);
}
