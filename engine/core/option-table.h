// Declarative option tables: one row per option (name, type, default, range, help) parses the command
// line, prints the usage text and reads the same options from a JSON object (scripted renders), with
// the same validation. Also the one number parser of the program.
//
//   const option_table t{.command = "render", .args = "RESULTS.npz", .min_args = 1, .max_args = 1,
//       .options = {{.name = "zone-scale", .type = option_type::number, .default_text = "2", .min = 0,
//                    .min_exclusive = true, .value_name = "K", .help = "zone radius in standard deviations"}}};
//   option_values v = parse_options(t, argc, argv, 2);    // throws usage_error "--zone-scale: must be > 0 (got -1)"
//   float k = float(v.number("zone-scale"));               // the default when not given; v.given(...) says
//   option_values j = options_from_json(t, obj, "/render"); // "/render/zone-scale: must be > 0 (got -1)"
//
// JSON keys are the option names as on the command line ("zone-scale"); flags are booleans (false:
// absent), integer lists are arrays of integers, the positional arguments are the keys in `json_args`.
#pragma once
#include "engine/core/error.h"

#include <nlohmann/json_fwd.hpp>

#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mdmp {

// The one number parser: the whole text must be the number (no trailing characters, finite; integers in
// base 10). nullopt when it is not.
std::optional<double> to_number(std::string_view text);
std::optional<long long> to_integer(std::string_view text);

enum class option_type { flag, integer, number, string, choice, int_list };

struct option_spec {
    const char * name = "";                // "zone-scale": --zone-scale, JSON key "zone-scale"
    option_type type = option_type::flag;
    const char * default_text = nullptr;   // parsed like a given value; nullptr: no default (unset)
    double min = -std::numeric_limits<double>::infinity(); // integer, number, int_list elements
    double max = std::numeric_limits<double>::infinity();
    bool min_exclusive = false;            // "> min" instead of ">= min"
    const char * choices = nullptr;        // choice: "front|side|top"
    const char * value_name = nullptr;     // "N", "FILE.mp4" in the usage text
    const char * help = "";
    const char * default_help = nullptr;   // shown instead of default_text ("the model's")
};

struct option_table {
    const char * command = "";             // "render": for the usage line and messages
    const char * args = "";                // positional arguments in the usage line: "RESULTS.npz"
    int min_args = 0, max_args = 0;        // how many positional arguments
    std::vector<const char *> json_args{}; // JSON keys of the positional arguments, in order ("input")
    const char * summary = "";             // one line under the usage line
    std::vector<option_spec> options{};
    const char * footer = nullptr;         // paragraphs after the option list
};

struct option_value {
    bool given = false;                    // on the command line / in the JSON object
    bool set = false;                      // given, or a default
    std::string text;                      // string, choice; the raw text otherwise
    double number = 0;                     // integer, number, flag (1 when set)
    std::vector<int> ints;                 // int_list
};

class option_values {
public:
    std::vector<std::string> args;         // positional arguments
    std::map<std::string, option_value> values;

    bool given(const std::string & name) const { return get(name).given; }
    bool has(const std::string & name) const { return get(name).set; } // given or defaulted
    bool flag(const std::string & name) const { return get(name).set; }
    long long integer(const std::string & name) const;
    double number(const std::string & name) const;
    const std::string & text(const std::string & name) const;
    const std::vector<int> & ints(const std::string & name) const;
    // The value only when given explicitly (so a default is never mistaken for a choice of the user).
    std::optional<long long> given_integer(const std::string & name) const;
    std::optional<double> given_number(const std::string & name) const;
    const option_value & get(const std::string & name) const; // throws std::logic_error for a name not in the table

private:
    const option_value & set_value(const std::string & name) const;
};

// Parses argv[first..argc): "--name value", "--name=value", "--flag", positional arguments. Throws
// usage_error naming the option: unknown option, missing value, not a number, out of range, not a choice,
// a value given to a flag, too many or too few positional arguments.
option_values parse_options(const option_table & table, int argc, char ** argv, int first);
option_values parse_options(const option_table & table, const std::vector<std::string> & argv);

// The same options from a JSON object; errors name the JSON pointer (`pointer` + "/" + key).
option_values options_from_json(const option_table & table, const nlohmann::json & object, const std::string & pointer = "");

// "usage: mdmp COMMAND ARGS [options]", the summary and one line per option with its default and range.
std::string usage_text(const option_table & table);

} // namespace mdmp
