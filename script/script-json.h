// Reads a render script (docs/script-format.md) from JSON into script/script.h's plain data, checking
// every field: types, ranges, unknown keys, references between inputs, panels and cameras. Every error
// names the script and the JSON pointer of the field ("demo.json: /panels/2/zones/scale: must be > 0
// (got -1)"); all of them are reported at once. Files are not opened here (script/script-inputs.h does).
//
//   std::vector<batch_item> items = read_script_file("compare.json");  // one item unless it is a batch
#pragma once
#include "script/script.h"

#include <nlohmann/json_fwd.hpp>

#include <string>
#include <vector>

namespace mdmp::script {

inline constexpr int max_panels = 64;
inline constexpr long long max_output_frames = 200000; // about 2.8 hours at 20 fps

// The script's items: one for a plain script; one per input for a batch ("batch": {"inputs": [...]}),
// with "{name}", "{input}" and "{index}" substituted in the template's strings. An item whose script is
// wrong carries its error and no script; a wrong plain script (or a wrong batch form) throws
// mdmp::error with one line per error.
// `scale` multiplies every size in pixels (previews, tests): 0.5 renders a 1920x1080 script at 960x540.
std::vector<batch_item> read_script_file(const std::string & path, double scale = 1);
// The same from the script's text; `path` names it in errors and its folder is the inputs' base.
std::vector<batch_item> read_script_text(const std::string & text, const std::string & path, double scale = 1);
std::vector<batch_item> read_script_json(const nlohmann::json & j, const std::string & file, const std::string & folder, double scale = 1);

// One script from its JSON (after any batch substitution). Throws mdmp::error, one line per error.
script parse_script(const nlohmann::json & j, const std::string & file, const std::string & folder, double scale = 1);

} // namespace mdmp::script
