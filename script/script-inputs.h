// The inputs of a render script, made ready to draw: results files read, motion files loaded as ground
// truth, predictions run on the engine (or taken from the prediction cache, keyed by every parameter and
// by the bytes of the model and the input). Checks come first and name the JSON pointer of the input;
// nothing is run before every input has been checked.
//
//   check_inputs(s);                                  // files exist and read, models load, reps and tracks fit
//   std::vector<prediction_results> in = resolve_inputs(s, {.cache_dir = "~/.cache/mdmp/predictions"});
#pragma once
#include "engine/prediction/results.h"
#include "script/script.h"

#include <functional>
#include <string>
#include <vector>

namespace mdmp::script {

struct input_options {
    std::string cache_dir{};          // "": no cache (every prediction runs)
    int threads = 0;                // compute threads (0: all cores)
    std::function<void(const std::string & input, int step, int steps, bool cached)> on_progress{}; // predictions
    std::function<void(const std::string & note)> on_note{};
};

// The default cache folder: $MDMP_CACHE, else $XDG_CACHE_HOME/mdmp/predictions, else ~/.cache/mdmp/predictions.
std::string default_cache_dir();

// A file named by the script, resolved against its folder (absolute paths stay as they are).
std::string resolve_path(const script & s, const std::string & path);

// Every check that needs the files but runs nothing: inputs exist and read, models load, the panels'
// repetitions, zone statistics and denoise directives fit their inputs. Marks the predictions that a
// denoise directive needs with keep_steps. Throws mdmp::error, one line per error, each naming the script
// and the JSON pointer.
void check_inputs(script & s);

// One prediction_results per input, in s.inputs order (motion files: the motion as ground truth and as its
// one "repetition", prefix 0, no uncertainty).
std::vector<prediction_results> resolve_inputs(const script & s, const input_options & opt);

// The cache key of a prediction: SHA-256 over its parameters, the model's bytes and the input's bytes.
std::string prediction_key(const script & s, const predict_spec & p);

} // namespace mdmp::script
