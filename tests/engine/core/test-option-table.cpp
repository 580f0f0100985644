// The declarative option table: the command line and JSON give the same values with the same checks,
// defaults apply only where nothing was given, errors name the option (--name) or the JSON pointer.
#include "engine/core/option-table.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

using namespace mdmp;
using json = nlohmann::json;

namespace {

const option_table & table() {
    using t = option_type;
    static const option_table tb{
        .command = "demo",
        .args = "IN.npz",
        .min_args = 1,
        .max_args = 1,
        .json_args = {"input"},
        .summary = "a test table",
        .options = {
            {.name = "reps", .type = t::integer, .default_text = "10", .min = 1, .max = 1000, .value_name = "R", .help = "repetitions"},
            {.name = "zone-scale", .type = t::number, .default_text = "2", .min = 0, .min_exclusive = true, .value_name = "K", .help = "zone radius"},
            {.name = "out", .type = t::string, .value_name = "DIR", .help = "output folder"},
            {.name = "camera", .type = t::choice, .default_text = "front", .choices = "front|side|top", .help = "camera"},
            {.name = "zone-joints", .type = t::int_list, .min = 0, .max = 21, .value_name = "J,J", .help = "joints"},
            {.name = "no-gt", .help = "hide the ground truth"},
            {.name = "guidance", .type = t::number, .value_name = "G", .help = "guidance", .default_help = "the model's"},
        },
    };
    return tb;
}

std::string cli_error(const std::vector<std::string> & args) {
    try {
        parse_options(table(), args);
    } catch (const usage_error & e) {
        return e.what();
    }
    return "(no error)";
}

std::string json_error(const json & j) {
    try {
        options_from_json(table(), j, "/render");
    } catch (const usage_error & e) {
        return e.what();
    }
    return "(no error)";
}

} // namespace

TEST(OptionTable, NumberParser) {
    EXPECT_EQ(to_integer("42"), 42);
    EXPECT_EQ(to_integer("-7"), -7);
    EXPECT_FALSE(to_integer("4.5"));
    EXPECT_FALSE(to_integer("12abc"));
    EXPECT_FALSE(to_integer(""));
    EXPECT_FALSE(to_integer(" 3"));
    EXPECT_FALSE(to_integer("99999999999999999999999"));
    EXPECT_DOUBLE_EQ(*to_number("2.5"), 2.5);
    EXPECT_DOUBLE_EQ(*to_number("-1e-3"), -1e-3);
    EXPECT_FALSE(to_number("nan"));
    EXPECT_FALSE(to_number("inf"));
    EXPECT_FALSE(to_number("1e999"));
    EXPECT_FALSE(to_number("2.5x"));
}

TEST(OptionTable, DefaultsAndGiven) {
    const option_values v = parse_options(table(), {"r.npz"});
    ASSERT_EQ(v.args, std::vector<std::string>{"r.npz"});
    EXPECT_EQ(v.integer("reps"), 10);
    EXPECT_FALSE(v.given("reps"));
    EXPECT_TRUE(v.has("reps"));
    EXPECT_DOUBLE_EQ(v.number("zone-scale"), 2.0);
    EXPECT_EQ(v.text("camera"), "front");
    EXPECT_FALSE(v.flag("no-gt"));
    EXPECT_FALSE(v.has("guidance"));
    EXPECT_FALSE(v.given_number("guidance"));
    EXPECT_FALSE(v.given_integer("reps")) << "a default is not a given value";
    EXPECT_TRUE(v.ints("zone-joints").empty());
    EXPECT_THROW(v.number("guidance"), std::logic_error) << "no value and no default";
    EXPECT_THROW(v.given("no-such-option"), std::logic_error);
}

TEST(OptionTable, CliAndJsonGiveTheSameValues) {
    const option_values c = parse_options(table(), {"--reps", "3", "r.npz", "--zone-scale=0.5", "--camera", "side", "--zone-joints", "15,20,0", "--no-gt",
                                                    "--out", "frames", "--guidance", "0"});
    const option_values j = options_from_json(
        table(), json{{"input", "r.npz"}, {"reps", 3}, {"zone-scale", 0.5}, {"camera", "side"}, {"zone-joints", {15, 20, 0}}, {"no-gt", true}, {"out", "frames"},
                      {"guidance", 0}});
    for (const option_values * v : {&c, &j}) {
        EXPECT_EQ(v->args, std::vector<std::string>{"r.npz"});
        EXPECT_EQ(v->integer("reps"), 3);
        EXPECT_EQ(v->given_integer("reps"), 3);
        EXPECT_DOUBLE_EQ(v->number("zone-scale"), 0.5);
        EXPECT_EQ(v->text("camera"), "side");
        EXPECT_EQ(v->ints("zone-joints"), (std::vector<int>{15, 20, 0}));
        EXPECT_TRUE(v->flag("no-gt"));
        EXPECT_EQ(v->text("out"), "frames");
        EXPECT_EQ(v->given_number("guidance"), 0.0);
    }
    // A false flag in JSON is an absent flag.
    EXPECT_FALSE(options_from_json(table(), json{{"input", "r.npz"}, {"no-gt", false}}).flag("no-gt"));
    // The last of a repeated option wins.
    EXPECT_EQ(parse_options(table(), {"r.npz", "--reps", "3", "--reps", "4"}).integer("reps"), 4);
}

TEST(OptionTable, CliErrorsNameTheOption) {
    EXPECT_EQ(cli_error({"r.npz", "--rep", "3"}), "unknown option --rep (see 'mdmp demo --help')");
    EXPECT_EQ(cli_error({"r.npz", "--reps"}), "--reps: needs a value R");
    EXPECT_EQ(cli_error({"r.npz", "--reps", "zero"}), "--reps: 'zero' is not an integer");
    EXPECT_EQ(cli_error({"r.npz", "--reps", "2.5"}), "--reps: '2.5' is not an integer");
    EXPECT_EQ(cli_error({"r.npz", "--reps", "0"}), "--reps: must be in 1..1000 (got 0)");
    EXPECT_EQ(cli_error({"r.npz", "--reps=1001"}), "--reps: must be in 1..1000 (got 1001)");
    EXPECT_EQ(cli_error({"r.npz", "--zone-scale", "0"}), "--zone-scale: must be > 0 (got 0)");
    EXPECT_EQ(cli_error({"r.npz", "--zone-scale", "big"}), "--zone-scale: 'big' is not a number");
    EXPECT_EQ(cli_error({"r.npz", "--camera", "fish-eye"}), "--camera: 'fish-eye' is not one of front, side, top");
    EXPECT_EQ(cli_error({"r.npz", "--zone-joints", "1,x"}), "--zone-joints: '1,x' is not a comma-separated list of integers");
    EXPECT_EQ(cli_error({"r.npz", "--zone-joints", "1,22"}), "--zone-joints: must be in 0..21 (got 22)");
    EXPECT_EQ(cli_error({"r.npz", "--no-gt=yes"}), "--no-gt: takes no value (got 'yes')");
    EXPECT_EQ(cli_error({}), "missing IN.npz (see 'mdmp demo --help')");
    EXPECT_EQ(cli_error({"a.npz", "b.npz"}), "unexpected argument 'b.npz': expected IN.npz (see 'mdmp demo --help')");
    // Every error is a usage error, which is an mdmp::error.
    EXPECT_THROW(parse_options(table(), {"r.npz", "--reps", "0"}), mdmp::error);
}

TEST(OptionTable, JsonErrorsNameThePointer) {
    const json ok = {{"input", "r.npz"}};
    auto with = [&](const char * key, json value) {
        json j = ok;
        j[key] = std::move(value);
        return j;
    };
    EXPECT_EQ(json_error(with("zone-scale", -1)), "/render/zone-scale: must be > 0 (got -1)");
    EXPECT_EQ(json_error(with("zone-scale", "2")), "/render/zone-scale: must be a number");
    EXPECT_EQ(json_error(with("reps", 2.5)), "/render/reps: must be an integer");
    EXPECT_EQ(json_error(with("reps", 5000)), "/render/reps: must be in 1..1000 (got 5000)");
    EXPECT_EQ(json_error(with("camera", "fish-eye")), "/render/camera: 'fish-eye' is not one of front, side, top");
    EXPECT_EQ(json_error(with("no-gt", 1)), "/render/no-gt: must be true or false");
    EXPECT_EQ(json_error(with("zone-joints", json::array({1, "a"}))), "/render/zone-joints: must be a non-empty array of integers");
    EXPECT_EQ(json_error(with("zonescale", 2)), "/render/zonescale: unknown key (see 'mdmp demo --help')");
    EXPECT_EQ(json_error(json{{"reps", 2}}), "/render: missing key \"input\"");
    EXPECT_EQ(json_error(json::array()), "/render: must be a JSON object");
}

TEST(OptionTable, UsageListsEveryOption) {
    const std::string u = usage_text(table());
    EXPECT_EQ(u.rfind("usage: mdmp demo IN.npz [options]\n", 0), 0u) << u;
    for (const auto & o : table().options) EXPECT_NE(u.find(std::string("  --") + o.name), std::string::npos) << o.name << "\n" << u;
    EXPECT_NE(u.find("--reps R"), std::string::npos) << u;
    EXPECT_NE(u.find("repetitions (default 10; 1..1000)"), std::string::npos) << u;
    EXPECT_NE(u.find("zone radius (default 2; > 0)"), std::string::npos) << u;
    EXPECT_NE(u.find("--camera front|side|top"), std::string::npos) << u;
    EXPECT_NE(u.find("guidance (default: the model's)"), std::string::npos) << u;
    // One line per option after the header.
    EXPECT_EQ(std::count(u.begin(), u.end(), '\n'), 4 + long(table().options.size())) << u;
}
