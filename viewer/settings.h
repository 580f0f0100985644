// What the viewer remembers between runs, in config_dir() (viewer/imgui-layer.h): recent files (one path
// a line, newest first) and the window's size. Reading a missing or damaged file gives the defaults;
// writing failures are ignored (settings are a convenience, never an error).
#pragma once
#include <string>
#include <vector>

namespace mdmp::viewer {

inline constexpr int max_recent_files = 10;

struct viewer_settings {
    std::vector<std::string> recent_files;
    int width = 1280, height = 800;
};

viewer_settings load_settings(const std::string & dir);
void save_settings(const std::string & dir, const viewer_settings & s);
// Moves path to the front (absolute), drops duplicates, keeps max_recent_files.
void add_recent(std::vector<std::string> & recent, const std::string & path);

} // namespace mdmp::viewer
