// `mdmp render`: a results file through one render job (render/render-job.h), or a JSON script of
// inputs, panels, a timeline and outputs (script/, docs/script-format.md), plain or a batch, optionally
// one shard of it. Parses and prints; errors are thrown and printed once by main().
#include "app/commands.h"
#include "app/progress.h"
#include "engine/core/error.h"
#include "engine/core/option-table.h"
#include "render/render-job.h"
#include "script/script-json.h"
#include "script/script-render.h"

#include <cstdio>
#include <string>

using namespace mdmp;
using namespace mdmp::render;

const option_table & render_script_options();

namespace {

// The first argument that is neither an option nor an option's value (--bone-map MAP.json, --calibration
// Z.json) names a script when it ends in .json.
bool is_script(int argc, char ** argv) {
    auto takes_value = [](const std::string & name) {
        for (const option_table * t : {&render_job_options(), &render_script_options()})
            for (const option_spec & o : t->options)
                if (name == o.name) return o.type != option_type::flag;
        return false;
    };
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (a.rfind("--", 0) == 0) {
            if (a.find('=') == std::string::npos && takes_value(a.substr(2))) ++i;
            continue;
        }
        return a.size() > 5 && a.compare(a.size() - 5, 5, ".json") == 0;
    }
    return false;
}

// "I/N" with 0 <= I < N.
void parse_shard(const std::string & t, int & index, int & count) {
    const size_t slash = t.find('/');
    const auto i = slash == std::string::npos ? std::nullopt : to_integer(t.substr(0, slash));
    const auto n = slash == std::string::npos ? std::nullopt : to_integer(t.substr(slash + 1));
    if (!i || !n || *n < 1 || *i < 0 || *i >= *n || *n > 100000) fail_usage("--shard: expected I/N with 0 <= I < N (got '%s')", t.c_str());
    index = int(*i), count = int(*n);
}

int render_one_script(int argc, char ** argv) {
    const option_values v = parse_options(render_script_options(), argc, argv, 2);
    int shard = 0, shards = 1;
    if (v.given("shard")) parse_shard(v.text("shard"), shard, shards);
    const bool quiet = v.flag("quiet");
    script::render_options o;
    o.out_dir = v.text("out-dir");
    o.resume = v.flag("resume");
    o.inputs.cache_dir = v.flag("no-cache") ? "" : v.given("cache") ? v.text("cache") : script::default_cache_dir();
    o.inputs.threads = int(v.integer("threads"));
    o.egl.platform = v.text("egl-platform");

    std::vector<script::batch_item> items = script::read_script_file(v.args[0], v.number("scale"));
    const bool batch = items.size() > 1 || !items[0].input.empty();
    if (v.given("shard") && !batch) fail_usage("--shard splits a batch; %s is a plain script", v.args[0].c_str());
    int failed = 0, done = 0;
    std::string failures;
    for (size_t k = 0; k < items.size(); ++k) {
        if (int(k % size_t(shards)) != shard) continue;
        script::batch_item & it = items[k];
        const std::string who = batch ? "item " + std::to_string(k) + " (" + it.name + ")" : "";
        try {
            if (!it.error.empty()) throw mdmp::error(it.error);
            if (v.flag("check")) {
                script::check_script(it.s, o);
                if (!quiet) std::printf("%s%s: the script and its files check out (%zu panels, %zu outputs)\n", v.args[0].c_str(), batch ? (" " + who).c_str() : "", it.s.panels.size(), it.s.outputs.size());
                ++done;
                continue;
            }
            const progress_bar predict_bar("predict", quiet), render_bar("render ", quiet);
            script::render_callbacks cb;
            cb.on_predict = [&](const std::string & input, int step, int steps, bool cached) {
                if (cached) {
                    if (!quiet) std::fprintf(stderr, "predict: %s from the cache\n", input.c_str());
                    return;
                }
                predict_bar.show(step, steps, format("%s: step %d/%d", input.c_str(), step, steps));
            };
            cb.on_note = [&](const std::string & n) {
                if (!quiet) std::fprintf(stderr, "note: %s\n", n.c_str());
            };
            cb.on_setup = [&](const std::string & s) {
                if (!quiet) std::fprintf(stderr, "render: %s\n", s.c_str());
            };
            cb.on_frame = [&](int d, int total) { render_bar.show(d, total, format("%d/%d", d, total)); };
            const script::render_report r = script::render_script(it.s, o, cb);
            ++done;
            if (quiet) continue;
            for (const std::string & w : r.written) std::printf("%s%s\n", batch ? (who + ": ").c_str() : "", w.c_str());
            std::printf("%s%d frames (%d drawn) in %.1f s, predictions %.1f s\n", batch ? (who + ": ").c_str() : "", r.frames, r.drawn, r.seconds, r.predict_seconds);
        } catch (const mdmp::error & e) {
            if (!batch) throw;
            ++failed;
            std::string m = e.what();
            if (const size_t nl = m.find('\n'); nl != std::string::npos) m = m.substr(0, nl) + " (and more)";
            std::fprintf(stderr, "mdmp render: %s failed: %s\n", who.c_str(), m.c_str());
            failures += (failures.empty() ? "" : ", ") + std::to_string(k) + " (" + it.name + ")";
        }
    }
    if (batch) {
        std::printf("batch: %d of %d item%s done%s%s\n", done, done + failed, done + failed == 1 ? "" : "s",
                    shards > 1 ? format(" (shard %d/%d of %zu items)", shard, shards, items.size()).c_str() : "", failed ? ("; failed: " + failures).c_str() : "");
    }
    return !failed ? 0 : done ? exit_partial : 1;
}

} // namespace

const option_table & render_script_options() {
    using t = option_type;
    static const option_table tb{
        .command = "render",
        .args = "SCRIPT.json",
        .min_args = 1,
        .max_args = 1,
        .summary = "renders a script (docs/script-format.md): inputs, panels, timeline, overlays and outputs in one JSON file",
        .options = {
            {.name = "out-dir", .type = t::string, .value_name = "DIR", .help = "the outputs' paths are relative to DIR", .default_help = "the current folder"},
            {.name = "resume", .help = "keep the frames and images a previous (interrupted) run completed"},
            {.name = "shard", .type = t::string, .value_name = "I/N", .help = "of a batch, render items I, I+N, I+2N, ... (0 <= I < N)"},
            {.name = "check", .help = "check the script and its files, render nothing"},
            {.name = "scale", .type = t::number, .default_text = "1", .min = 0.05, .max = 4, .value_name = "F", .help = "multiply every size in pixels by F (0.25: a quick preview)"},
            {.name = "cache", .type = t::string, .value_name = "DIR", .help = "the prediction cache", .default_help = "$MDMP_CACHE or ~/.cache/mdmp/predictions"},
            {.name = "no-cache", .help = "run every prediction, keep none"},
            {.name = "threads", .type = t::integer, .default_text = "0", .min = 0, .value_name = "N", .help = "compute threads for predictions (0: all cores)"},
            {.name = "egl-platform", .type = t::choice, .choices = "device|surfaceless|gbm|default", .help = "EGL platform", .default_help = "auto, or $MDMP_EGL_PLATFORM"},
            {.name = "quiet", .help = "no progress, no summary"},
        },
        .footer = "Exit codes: 0 every item rendered, 1 the script is wrong (or every item of a batch failed), 2 usage,\n"
                  "3 partial: a batch rendered its good items and named each failed one in one line.\n",
    };
    return tb;
}

int cmd_render(int argc, char ** argv) {
    if (is_script(argc, argv)) return render_one_script(argc, argv);
    const option_values v = parse_options(render_job_options(), argc, argv, 2);
    const render_job job = job_from_options(v);
    const bool quiet = v.flag("quiet");
    const progress_bar bar("render", quiet);
    render_callbacks cb;
    cb.on_setup = [&](const render_setup & s) {
        if (quiet) return;
        std::fprintf(stderr, "render: %s, %dx%d, MSAA %d%s%s\n", s.context.c_str(), s.width, s.height, s.msaa, s.fxaa ? " + FXAA" : "",
                     s.msaa_why.c_str());
        std::fprintf(stderr, "render: zones: %s\n", s.transparency.c_str());
        if (!s.body.empty()) std::fprintf(stderr, "render: body: %s\n", s.body.c_str());
        if (!s.helpers.empty()) std::fprintf(stderr, "render: %s\n", s.helpers.c_str());
    };
    cb.on_frame = [&](int done, int total) { bar.show(done, total, format("%d/%d", done, total)); };
    const render_summary r = run_render_job(job, cb);
    if (quiet) return 0;
    if (!r.image.empty()) std::printf("%s: %s\n", r.image.c_str(), r.image_what.c_str());
    if (r.frames == 0) return 0;
    if (!job.png_dir.empty()) std::printf("%s: %d PNG frames\n", job.png_dir.c_str(), r.frames);
    if (!job.video.empty())
        std::printf("%s: %d frames at %g fps (%s, %s)\n", job.video.c_str(), r.frames, double(r.video_fps), r.codec.c_str(), r.video_backend.c_str());
    std::printf("rendered %d frames in %.2f s (%.1f frames/s%s)\n", r.frames, r.seconds, r.frames / r.seconds,
                r.helper_frames > 0 ? format(", %d by the helper", r.helper_frames).c_str() : "");
    return 0;
}
