// The mdmp commands: each parses its options with its table and prints what it did; the work is in
// engine/ and render/. Registered in app/main.cpp; errors are thrown (usage_error: exit 2, else 1).
#pragma once
#include "engine/core/option-table.h"

namespace mdmp {

inline constexpr int max_reps = 1000; // --reps of predict, sample and view

// Exit codes (docs/cli.md): 0 success, 1 the work failed, 2 usage, 3 partial: a batch (render SCRIPT.json
// with "batch", eval over several items) finished every good item and named each bad one in one line.
inline constexpr int exit_partial = 3;

// --prefix-fade of predict and eval (app/predict-command.cpp): its table row, and its value, refused as a
// usage error when --reconstructed-prefix drops the observed prefix it would join.
option_spec prefix_fade_option(const char * help);
int prefix_fade_value(const option_values & v);

int cmd_info(int argc, char ** argv);     // app/info-command.cpp
int cmd_convert(int argc, char ** argv);  // app/convert-command.cpp
int cmd_predict(int argc, char ** argv);  // app/predict-command.cpp
int cmd_sample(int argc, char ** argv);   // app/predict-command.cpp
int cmd_eval(int argc, char ** argv);     // app/eval-command.cpp
#ifdef MDMP_HAVE_VIEWER
int cmd_view(int argc, char ** argv);     // app/view-command.cpp
const option_table & view_options();
#endif

const option_table & info_options();
const option_table & convert_options();
const option_table & predict_options();
const option_table & sample_options();
const option_table & eval_options_table();

} // namespace mdmp
