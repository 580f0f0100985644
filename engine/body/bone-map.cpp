#include "engine/body/bone-map.h"

#include "engine/core/error.h"

#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

namespace mdmp::body {

extern const char * const builtin_bone_maps_json[];
extern const int builtin_bone_maps_count;

bone_map parse_bone_map(const std::string & text, const std::string & where) {
    const char * w = where.c_str();
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(text);
    } catch (const std::exception & e) {
        fail("%s: bone map is not valid JSON: %s", w, e.what());
    }
    if (!j.is_object()) fail("%s: a bone map is a JSON object with 'bones'", w);
    bone_map m;
    m.where = where;
    m.name = j.contains("name") && j["name"].is_string() ? j["name"].get<std::string>() : where;
    m.description = j.contains("description") && j["description"].is_string() ? j["description"].get<std::string>() : "";
    if (!j.contains("bones") || !j["bones"].is_object()) fail("%s: bones: the map needs a 'bones' object (joint name -> bone name)", w);
    const auto & bs = j["bones"];
    for (auto it = bs.begin(); it != bs.end(); ++it) {
        bool known = false;
        for (const char * n : skeleton::names) known |= it.key() == n;
        if (!known) fail("%s: bones: '%s' is not one of the 22 joint names (pelvis, left_hip, ...)", w, it.key().c_str());
        if (!it.value().is_string() || it.value().get<std::string>().empty()) fail("%s: bones: '%s' must be a bone name", w, it.key().c_str());
    }
    for (int k = 0; k < skeleton::n_joints; ++k) {
        const char * n = skeleton::names[size_t(k)];
        if (!bs.contains(n)) fail("%s: bones: no bone for '%s'", w, n);
        m.bones[size_t(k)] = bs[n].get<std::string>();
    }
    return m;
}

bone_map load_bone_map(const std::string & path) {
    std::ifstream f(path);
    if (!f) fail("%s: cannot open the bone map", path.c_str());
    std::stringstream ss;
    ss << f.rdbuf();
    return parse_bone_map(ss.str(), path);
}

std::vector<bone_map> builtin_bone_maps() {
    std::vector<bone_map> v;
    for (int i = 0; i < builtin_bone_maps_count; ++i) v.push_back(parse_bone_map(builtin_bone_maps_json[i], "built-in bone map"));
    for (bone_map & m : v) m.where = "built-in bone map " + m.name;
    return v;
}

bone_map builtin_bone_map(const std::string & name) {
    std::string known;
    for (bone_map & m : builtin_bone_maps()) {
        if (m.name == name) return m;
        known += (known.empty() ? "" : ", ") + m.name;
    }
    fail("bone map '%s' is not built in; known: %s", name.c_str(), known.c_str());
}

} // namespace mdmp::body
