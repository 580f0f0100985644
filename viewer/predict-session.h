// A prediction from the viewer, off the UI thread: the model and the input are loaded and prepared on a
// worker (engine/prediction/pipeline.h), then run on engine_thread with x̂0 snapshots and keep_steps (so
// the denoising slider works on the result). No call blocks on the work; errors come back as one line.
//
//   predict_session ps;                                   // one per viewer (owns the engine thread)
//   ps.start(state.predict, state.results ? &*state.results : nullptr);
//   // each UI frame:
//   predict_poll p = ps.poll();                           // progress; p.live: new x̂0 as results to show
//   state.predict.running = p.running;  state.predict.step = p.step;  state.predict.steps = p.steps;
//   if (p.live) show(*p.live);
//   if (auto o = ps.finished()) { if (o->results) state.results = std::move(*o->results); else state.predict.error = o->error; }
//   if (key == ESC) ps.cancel();                          // finished() then gives cancelled = true, no results
#pragma once
#include "engine/prediction/engine-thread.h"
#include "engine/prediction/results.h"
#include "viewer/viewer-state.h"

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace mdmp {
struct mdmp_model;
}

namespace mdmp::viewer {

// The request the session runs, as pipeline.h builds it (also used by tests to compare with run_prediction).
// Input: p.input_path when set (any pipeline.h motion file; prefix_start frames skipped), else the loaded
// results' ground truth from frame p.prefix_start (written to a temporary positions .npy). Throws mdmp::error.
struct prepared_prediction {
    std::shared_ptr<const mdmp_model> model;
    prediction_request request;
    std::vector<std::string> notes;
};
prepared_prediction prepare_prediction(const predict_state & p, const prediction_results * loaded);

struct predict_poll {
    bool running = false;                         // preparing or sampling
    int step = 0, steps = 0;                      // steps done, T (0 while preparing)
    std::optional<prediction_results> live;       // set when a new x̂0 snapshot arrived (results_from_snapshot)
    int live_step = -1;                           // its step index (0 = first)
};

struct predict_outcome {
    std::optional<prediction_results> results;    // on success (with steps_x0_xyz)
    bool cancelled = false;
    std::string error;                            // one line ("" on success or cancel)
    std::vector<std::string> notes;               // pipeline notes (trim, text encoding, guidance)
};

class predict_session {
public:
    explicit predict_session(int compute_threads = 0);
    ~predict_session(); // cancels and joins
    predict_session(const predict_session &) = delete;
    predict_session & operator=(const predict_session &) = delete;

    // Starts a prediction (cancelling a running one). Copies what it needs from p and loaded.
    void start(const predict_state & p, const prediction_results * loaded);
    predict_poll poll();
    void cancel();
    bool running() const;
    // Once per prediction, after it ended: the outcome; nullopt while running or when already taken.
    std::optional<predict_outcome> finished();

private:
    struct shared;
    void join_prep();

    engine_thread engine_;
    std::shared_ptr<shared> sh_;
    std::thread prep_;
};

} // namespace mdmp::viewer
