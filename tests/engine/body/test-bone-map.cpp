// engine/body/bone-map.h: the built-in maps parse and name 22 distinct bones; errors name the file and the field.
#include "engine/body/bone-map.h"

#include "engine/core/error.h"

#include <gtest/gtest.h>

#include <set>

namespace mdmp::body {
namespace {

std::string error_of(const std::string & json) {
    try {
        parse_bone_map(json, "map.json");
    } catch (const mdmp::error & e) {
        return e.what();
    }
    return "";
}

TEST(BoneMap, BuiltInMapsNameTwentyTwoDistinctBones) {
    const auto maps = builtin_bone_maps();
    ASSERT_GE(maps.size(), 2u);
    for (const bone_map & m : maps) {
        const std::set<std::string> distinct(m.bones.begin(), m.bones.end());
        EXPECT_EQ(distinct.size(), 22u) << m.name;
    }
    EXPECT_EQ(builtin_bone_map("mixamo").bones[skeleton::pelvis], "mixamorig:Hips");
    EXPECT_EQ(builtin_bone_map("bcn-epileptic").bones[skeleton::head], "B_Neck");
    EXPECT_THROW(builtin_bone_map("nope"), mdmp::error);
}

TEST(BoneMap, ErrorsNameTheFileAndTheField) {
    EXPECT_NE(error_of("{").find("map.json: bone map is not valid JSON"), std::string::npos);
    EXPECT_NE(error_of("{\"name\": \"x\"}").find("map.json: bones:"), std::string::npos);
    EXPECT_NE(error_of("{\"bones\": {\"pelvis\": \"Hips\"}}").find("map.json: bones: no bone for 'left_hip'"), std::string::npos);
    EXPECT_NE(error_of("{\"bones\": {\"tail\": \"T\"}}").find("map.json: bones: 'tail' is not one of the 22 joint names"), std::string::npos);
    EXPECT_NE(error_of("{\"bones\": {\"pelvis\": 3}}").find("map.json: bones: 'pelvis' must be a bone name"), std::string::npos);
}

} // namespace
} // namespace mdmp::body
