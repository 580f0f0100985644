// Recent files and the window size (see settings.h).
#include "viewer/settings.h"

#include "engine/core/atomic-file.h"
#include "engine/core/error.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

namespace mdmp::viewer {

viewer_settings load_settings(const std::string & dir) {
    viewer_settings s;
    if (dir.empty()) return s;
    std::ifstream recent(dir + "/recent-files.txt");
    for (std::string line; std::getline(recent, line) && int(s.recent_files.size()) < max_recent_files;)
        if (!line.empty()) s.recent_files.push_back(line);
    std::ifstream size(dir + "/window.txt");
    int w = 0, h = 0;
    if (size >> w >> h && w >= 200 && h >= 150 && w <= 16384 && h <= 16384) {
        s.width = w;
        s.height = h;
    }
    return s;
}

void save_settings(const std::string & dir, const viewer_settings & s) {
    if (dir.empty()) return;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    std::string recent;
    for (const auto & f : s.recent_files) recent += f + '\n';
    // Settings are a convenience: a read-only config folder must not stop the viewer from closing.
    try {
        write_file_atomically(dir + "/recent-files.txt", recent);
        write_file_atomically(dir + "/window.txt", std::to_string(s.width) + ' ' + std::to_string(s.height) + '\n');
    } catch (const mdmp::error &) {
    }
}

void add_recent(std::vector<std::string> & recent, const std::string & path) {
    std::error_code ec;
    std::string abs = std::filesystem::absolute(path, ec).lexically_normal().string();
    if (ec) abs = path;
    recent.erase(std::remove(recent.begin(), recent.end(), abs), recent.end());
    recent.insert(recent.begin(), abs);
    if (int(recent.size()) > max_recent_files) recent.resize(size_t(max_recent_files));
}

} // namespace mdmp::viewer
