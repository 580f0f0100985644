// `mdmp eval`: predictions over a data set -> metrics.json, per_item.csv and plots (docs/evaluation.md).
// Resumable: every finished item is a row of per_item.csv (or per_item.shard-I-of-N.csv), written after
// each item; a rerun computes only the missing items, and a run without --shard merges the shards' rows.
// The metrics are in engine/evaluation/; this file parses, schedules, prints and draws.
#include "app/commands.h"
#include "app/progress.h"
#include "engine/core/atomic-file.h"
#include "engine/core/sha256.h"
#include "engine/core/thread-pool.h"
#include "engine/evaluation/calibration.h"
#include "engine/evaluation/coverage.h"
#include "engine/evaluation/eval-items.h"
#include "engine/evaluation/item-metrics.h"
#include "engine/evaluation/report.h"
#include "engine/prediction/builtin-assets.h"

#ifdef MDMP_HAVE_RENDER
#include "render/plot.h"
#endif

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <unistd.h>

namespace mdmp {

namespace fs = std::filesystem;

const option_table & eval_options_table() {
    using t = option_type;
    static const option_table tb{
        .command = "eval",
        .args = "[FILES...]",
        .min_args = 0,
        .max_args = 100000,
        .summary = "evaluates a model over a data set: MPJPE, baselines, NPSS, sparsification/AUSE, zone coverage -> metrics.json, per_item.csv, plots",
        .options = {
            {.name = "model", .type = t::string, .value_name = "M.safetensors|builtin", .help = "model file", .default_help = "the built-in model"},
            {.name = "data", .type = t::string, .value_name = "cmu22:SPLIT|DIR[:SPLIT]",
             .help = "the CMU corpus's split (cmu22:test), a HumanML3D folder (its test split by default), or give motion FILES"},
            {.name = "corpus", .type = t::string, .value_name = "DIR", .help = "the CMU corpus folder (cmu22.npz, index.json)", .default_help = "$MDMP_CMU22_DIR"},
            {.name = "out", .type = t::string, .value_name = "DIR", .help = "output folder (required); rerunning into it resumes"},
            {.name = "reps", .type = t::integer, .default_text = "10", .min = 2, .max = max_reps, .value_name = "R", .help = "predicted futures per item"},
            {.name = "windows", .type = t::choice, .default_text = "first", .choices = "first|random|upstream", .help = "which window of a longer clip: its first, one at a seeded random start, or (HumanML3D) upstream's test protocol"},
            {.name = "every", .type = t::integer, .default_text = "1", .min = 1, .value_name = "K", .help = "every K-th item only"},
            {.name = "limit", .type = t::integer, .default_text = "0", .min = 0, .value_name = "N", .help = "the first N items (after --every; 0: all)"},
            {.name = "shard", .type = t::string, .value_name = "I/N", .help = "items I, I + N, ... only (1 <= I <= N); a run without --shard merges"},
            {.name = "seed", .type = t::integer, .default_text = "10", .min = 0, .value_name = "S", .help = "noise seed of item i: S + i"},
            {.name = "guidance", .type = t::number, .min = 0, .value_name = "G", .help = "guidance of the text condition", .default_help = "the model's"},
            {.name = "no-ablation", .help = "motion + text only (no motion-only run; half the time)"},
            {.name = "reconstructed-prefix", .help = "score the model's own first P frames (upstream) instead of the observed ones"},
            prefix_fade_option("as mdmp predict --prefix-fade"),
            {.name = "upstream-compat", .help = "print upstream's zero-padded batch mean (metrics.json always has both)"},
            {.name = "calibrate", .help = "fit calibrated zone scales on this data (split-conformal) -> DIR/zone-calibration.json"},
            {.name = "target", .type = t::number, .default_text = "0.9", .min = 0, .max = 0.999, .min_exclusive = true, .value_name = "P",
             .help = "coverage the calibrated zones reach"},
            {.name = "calibration", .type = t::string, .value_name = "FILE.json", .help = "report coverage with these calibrated zones too"},
            {.name = "no-plots", .help = "no PNG plots"},
            {.name = "threads", .type = t::integer, .default_text = "0", .min = 0, .value_name = "N", .help = "compute threads (0: all cores)"},
            {.name = "quiet", .help = "no progress bar"},
        },
        .footer = "FILES: motion files as mdmp predict reads them (each is one item, no text).\n"
                  "Writes DIR/metrics.json, DIR/per_item.csv and DIR/*.png once every item is done; with --shard only its rows.\n"
                  "Exit codes: 0 every item evaluated, 1 the work failed, 2 usage, 3 partial: some items were skipped (each named\n"
                  "in one line, its status in per_item.csv), the others evaluated.\n",
    };
    return tb;
}

namespace {

// The bar ends its line only at the last step: a message in between starts a new line.
const char * bar_newline(bool quiet) { return !quiet && isatty(2) ? "\n" : ""; }

std::string slurp(const std::string & path) {
    std::ifstream f(path, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

// What must agree between a run and the rows it resumes from.
nlohmann::ordered_json run_settings(const mdmp_model & m, const option_values & v, const eval_items & items) {
    nlohmann::ordered_json j;
    j["data"] = items.description;
    j["model"] = m.config.name;
    j["config_hash"] = sha256_hex(m.config_text);
    j["reps"] = v.integer("reps");
    j["seed"] = v.integer("seed");
    j["windows"] = v.text("windows");
    j["every"] = v.integer("every");
    j["limit"] = v.integer("limit");
    j["guidance"] = v.given("guidance") ? v.number("guidance") : -1.0;
    j["ablation"] = !v.flag("no-ablation");
    j["prefix"] = v.flag("reconstructed-prefix") ? "reconstructed" : "observed";
    if (!v.flag("reconstructed-prefix")) j["prefix_fade_frames"] = v.integer("prefix-fade");
    return j;
}

void print_table(const eval_summary & s, bool upstream) {
    std::printf("\nMPJPE (mm) by horizon%s, %d items%s\n  horizon", upstream ? ", upstream's zero-padded batch mean" : "", s.items,
                s.skipped ? format(" (%d skipped)", s.skipped).c_str() : "");
    std::vector<std::pair<std::string, std::string>> cols;
    for (const std::string & c : s.conditions) cols.push_back({c, c == "zero_velocity" ? "zero-vel" : c == "constant_velocity" ? "const-vel" : c});
    if (!upstream && s.mpjpe.count("text.best")) cols.push_back({"text.best", "best-of-R"});
    for (const auto & [k, name] : cols) std::printf(" %10s", name.c_str());
    std::printf("   items\n");
    for (int h = 0; h < n_horizons; ++h) {
        std::printf("  %5.1f s", double(horizon_s(h)));
        for (const auto & [k, name] : cols) std::printf(" %10.1f", upstream ? s.upstream_mpjpe.at(k)[size_t(h)] : s.mpjpe.at(k).value[size_t(h)]);
        std::printf("   %5d\n", s.mpjpe.at("text").count[size_t(h)]);
    }
    if (s.npss.count("text")) {
        std::printf("\nNPSS        0-1 s   1-2 s   2-4 s\n");
        for (const auto & [k, name] : cols) {
            if (!s.npss.count(k)) continue;
            std::printf("  %-9s", name.c_str());
            for (double v : s.npss.at(k)) std::printf(" %7.3f", v);
            std::printf("\n");
        }
    }
    if (!s.sparsification.empty()) {
        std::printf("\nAUSE (area to the oracle)   mean error (mm)   error share\n");
        for (const auto & [k, c] : s.sparsification)
            if (k != "oracle") std::printf("  %-20s %12.1f %14.4f\n", k.c_str(), c.ause_mean, c.ause_sum);
    }
}

#ifdef MDMP_HAVE_RENDER
void write_plots(const std::string & dir, const eval_summary & s, const std::string & title) {
    using render::plot_series;
    const render::rgba orange{0.9f, 0.45f, 0.1f, 1}, blue{0.15f, 0.35f, 0.75f, 1}, grey{0.45f, 0.45f, 0.45f, 1}, green{0.2f, 0.6f, 0.3f, 1},
        purple{0.55f, 0.3f, 0.7f, 1}, red{0.8f, 0.2f, 0.2f, 1};
    std::vector<double> hs;
    for (int k = 0; k < n_horizons; ++k) hs.push_back(horizon_s(k));
    auto series = [&](const char * key, const char * label, render::rgba c, bool dashed) {
        plot_series p{.label = label, .x = hs, .y = {}, .color = c, .dashed = dashed};
        for (double v : s.mpjpe.at(key).value) p.y.push_back(v);
        return p;
    };
    render::plot_spec m{.title = "MPJPE by horizon — " + title, .x_label = "horizon after the observed prefix (s)", .y_label = "MPJPE (mm)"};
    if (s.mpjpe.count("text")) m.series.push_back(series("text", "motion + text (mean of repetitions)", orange, false));
    if (s.mpjpe.count("motion")) m.series.push_back(series("motion", "motion only", purple, false));
    if (s.mpjpe.count("text.best")) m.series.push_back(series("text.best", "best repetition (oracle)", orange, true));
    if (s.mpjpe.count("zero_velocity")) m.series.push_back(series("zero_velocity", "zero velocity", grey, true));
    if (s.mpjpe.count("constant_velocity")) m.series.push_back(series("constant_velocity", "constant velocity", blue, true));
    write_file_atomically(dir + "/mpjpe-by-horizon.png", render::plot_png(m));

    if (s.sparsification.count("oracle")) {
        render::plot_spec p{.title = "Sparsification — " + title, .x_label = "fraction removed (most uncertain first)", .y_label = "mean error of the rest (mm)"};
        const std::map<std::string, std::pair<const char *, render::rgba>> look = {{"mode_divergence", {"mode divergence", orange}},
                                                                                  {"denoising", {"denoising fluctuation", purple}},
                                                                                  {"predicted_variance", {"predicted variance", blue}},
                                                                                  {"oracle", {"oracle", green}}};
        for (const auto & [k, c] : s.sparsification)
            p.series.push_back({.label = format("%s%s", look.at(k).first, k == "oracle" ? "" : format(" (AUSE %.0f mm)", c.ause_mean).c_str()),
                                .x = c.removed, .y = c.mean_error, .color = look.at(k).second, .dashed = k == "oracle"});
        write_file_atomically(dir + "/sparsification.png", render::plot_png(p));
    }
    if (!s.scales.empty()) {
        render::plot_spec c{.title = "Zone coverage — " + title, .x_label = "zone scale k (radius k·σ)", .y_label = "ground-truth joints inside", .y_max = 1.0};
        c.series.push_back({.label = "measured (all horizons)", .x = s.scales, .y = s.coverage_by_scale, .color = orange});
        plot_series g{.label = "isotropic Gaussian", .x = s.scales, .y = {}, .color = grey, .dashed = true, .markers = false};
        for (double k : s.scales) g.y.push_back(gaussian_zone_coverage(k));
        c.series.push_back(g);
        write_file_atomically(dir + "/coverage.png", render::plot_png(c));
        std::vector<double> c1, c2, cal;
        for (const auto & v : s.coverage_by_horizon) c1.push_back(v[0]), c2.push_back(v[1]);
        render::plot_spec h{.title = "Zone coverage by horizon — " + title, .x_label = "horizon after the observed prefix (s)", .y_label = "ground-truth joints inside", .y_max = 1.0};
        h.series.push_back({.label = "k = 1", .x = hs, .y = c1, .color = blue});
        h.series.push_back({.label = "k = 2", .x = hs, .y = c2, .color = orange});
        if (!s.calibrated_coverage.empty()) h.series.push_back({.label = "calibrated", .x = hs, .y = s.calibrated_coverage, .color = red});
        write_file_atomically(dir + "/coverage-by-horizon.png", render::plot_png(h));
    }
}
#endif

} // namespace

// 0 when every row is an evaluated item; 3 (partial) when some were skipped, each named on its own line as
// it happened; 1 when none was evaluated.
static int partial_exit(const std::vector<item_record> & rows) {
    const size_t skipped = size_t(std::count_if(rows.begin(), rows.end(), [](const item_record & r) { return !r.ok(); }));
    if (!skipped) return 0;
    std::fprintf(stderr, "eval: %zu of %zu items skipped (their status is in per_item.csv)\n", skipped, rows.size());
    return skipped < rows.size() ? exit_partial : 1;
}

int cmd_eval(int argc, char ** argv) {
    const option_values v = parse_options(eval_options_table(), argc, argv, 2);
    const std::string out = v.text("out");
    if (out.empty()) fail_usage("--out DIR is required (see 'mdmp eval --help')");
    if (v.text("data").empty() == v.args.empty()) fail_usage("give --data or motion FILES, one of them (see 'mdmp eval --help')");
    int shard = 0, shards = 1;
    if (v.given("shard")) {
        const std::string s = v.text("shard");
        const size_t slash = s.find('/');
        const auto i = slash == std::string::npos ? std::nullopt : to_integer(s.substr(0, slash));
        const auto n = slash == std::string::npos ? std::nullopt : to_integer(s.substr(slash + 1));
        if (!i || !n || *n < 1 || *i < 1 || *i > *n) fail_usage("--shard: expected I/N with 1 <= I <= N (got '%s')", s.c_str());
        shard = int(*i - 1), shards = int(*n);
    }
    const mdmp_model m = load_model_or_builtin(v.text("model"));
    eval_data_options d;
    d.spec = v.args.empty() ? v.text("data") : v.args[0];
    if (!v.args.empty()) d.files.assign(v.args.begin() + 1, v.args.end());
    d.corpus_dir = v.given("corpus") ? v.text("corpus") : (std::getenv("MDMP_CMU22_DIR") ? std::getenv("MDMP_CMU22_DIR") : "");
    d.windows = v.text("windows") == "random" ? window_choice::random : v.text("windows") == "upstream" ? window_choice::upstream : window_choice::first;
    d.seed = uint64_t(v.integer("seed"));
    eval_items all = list_eval_items(m, d);
    // --every, --limit: the selection; item i of the selection is index i (its seed is S + i).
    std::vector<size_t> pick;
    for (size_t i = 0; i < all.size(); i += size_t(v.integer("every"))) pick.push_back(i);
    if (v.integer("limit") > 0 && pick.size() > size_t(v.integer("limit"))) pick.resize(size_t(v.integer("limit")));
    eval_items items;
    items.description = all.description + (pick.size() == all.size() ? "" : format(", %zu selected", pick.size()));
    for (size_t i : pick) items.ids.push_back(all.ids[i]);
    items.load = [&all, pick](size_t i) { return all.load(pick.at(i)); };
    std::unique_ptr<zone_calibration> cal;
    if (!v.text("calibration").empty()) cal = std::make_unique<zone_calibration>(read_zone_calibration(v.text("calibration")));

    fs::create_directories(out);
    const std::string settings_path = out + "/run.json";
    const nlohmann::ordered_json settings = run_settings(m, v, items);
    if (fs::exists(settings_path)) {
        nlohmann::ordered_json old;
        try {
            old = nlohmann::ordered_json::parse(slurp(settings_path));
        } catch (const nlohmann::json::exception & e) {
            fail("%s: not valid JSON: %s", settings_path.c_str(), e.what());
        }
        for (const auto & [k, val] : settings.items())
            if (old.value(k, nlohmann::ordered_json()) != val)
                fail("%s: %s is %s, this run's is %s: the rows there are of another evaluation (use another --out)", settings_path.c_str(), k.c_str(),
                     old.value(k, nlohmann::ordered_json()).dump().c_str(), val.dump().c_str());
    } else {
        nlohmann::ordered_json first = settings;
        std::string cmdline = "mdmp";
        for (int a = 1; a < argc; ++a) cmdline += std::string(" ") + argv[a];
        first["command"] = cmdline; // of the first run into this folder; not compared
        write_file_atomically(settings_path, first.dump(1) + "\n");
    }

    // Rows already there: per_item.csv and every shard's file.
    std::map<size_t, item_record> done;
    for (const auto & e : fs::directory_iterator(out)) {
        const std::string name = e.path().filename().string();
        if (name.rfind("per_item", 0) != 0 || e.path().extension() != ".csv") continue;
        for (item_record & r : read_records_csv(e.path().string())) {
            if (r.index >= items.size() || items.ids[r.index] != r.id)
                fail("%s: item %zu is '%s', the data set's is '%s' (use another --out)", e.path().c_str(), r.index, r.id.c_str(),
                     r.index < items.size() ? items.ids[r.index].c_str() : "(none)");
            done.emplace(r.index, std::move(r));
        }
    }
    const std::string own = shards == 1 ? out + "/per_item.csv" : format("%s/per_item.shard-%d-of-%d.csv", out.c_str(), shard + 1, shards);
    std::vector<item_record> own_rows;
    if (fs::exists(own)) own_rows = read_records_csv(own);
    std::vector<size_t> todo;
    for (size_t i : shard_indices(items.size(), shard, shards))
        if (!done.count(i)) todo.push_back(i);

    eval_options o;
    o.reps = int(v.integer("reps"));
    o.seed = uint64_t(v.integer("seed"));
    o.ablation = !v.flag("no-ablation");
    o.observed_prefix = !v.flag("reconstructed-prefix");
    o.prefix_fade_frames = prefix_fade_value(v);
    if (v.given("guidance")) o.guidance = float(v.number("guidance"));
    const std::vector<std::string> conds = eval_conditions(m, o);
    std::fprintf(stderr, "%s: %zu items, %zu done before, %zu to run (%zu condition%s x %d repetitions)%s\n", items.description.c_str(), items.size(),
                 done.size(), todo.size(), conds.size(), conds.size() == 1 ? "" : "s", o.reps,
                 shards > 1 ? format(", shard %d/%d", shard + 1, shards).c_str() : "");
    std::unique_ptr<glove_encoder> enc;
    if (m.config.text_cond && !m.config.text_always_masked && m.config.text_encoder == glove_encoder_name) enc = std::make_unique<glove_encoder>(load_text_encoder());

    thread_pool pool(int(v.integer("threads")));
    const progress_bar bar("eval", v.flag("quiet"));
    const double per_item = double(conds.size()) * m.config.diffusion_steps;
    const auto t0 = std::chrono::steady_clock::now();
    for (size_t n = 0; n < todo.size(); ++n) {
        const size_t i = todo[n];
        item_record rec;
        try {
            const eval_item it = items.load(i);
            rec = evaluate_item(m, pool, enc.get(), it, i, o, [&](int step, int) {
                bar.show_eta(double(n) * per_item + step, double(todo.size()) * per_item, format("item %zu/%zu %s", n + 1, todo.size(), items.ids[i].c_str()));
            });
        } catch (const error & e) {
            rec = item_record{};
            rec.index = i;
            rec.id = items.ids[i];
            rec.status = e.what();
            std::fprintf(stderr, "%sskipped %s: %s\n", bar_newline(v.flag("quiet")), items.ids[i].c_str(), e.what());
        }
        done[i] = rec;
        own_rows.push_back(std::move(rec));
        write_file_atomically(own, encode_records_csv(own_rows));
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!todo.empty())
        std::fprintf(stderr, "evaluated %zu item%s in %.1f s (%.2f s per item)\n", todo.size(), todo.size() == 1 ? "" : "s", secs, secs / double(todo.size()));

    if (done.size() < items.size()) {
        std::printf("%zu of %zu items done; the other shards' rows are missing. Run the remaining shards, then the same command without --shard "
                    "to merge.\n",
                    done.size(), items.size());
        return partial_exit(own_rows);
    }
    std::vector<item_record> rows;
    for (auto & [i, r] : done) rows.push_back(r);
    write_file_atomically(out + "/per_item.csv", encode_records_csv(rows));
    const eval_summary s = summarize(rows, m.config.prefix_frames, float(m.config.fps), cal.get());
    eval_run_info info;
    info.data = items.description;
    info.model = m.config.name;
    info.config_hash = sha256_hex(m.config_text);
    info.windows = v.text("windows");
    info.reps = o.reps;
    info.seed = o.seed;
    if (cal) info.calibration = cal->label();
    write_file_atomically(out + "/metrics.json", encode_metrics_json(s, info));
    print_table(s, v.flag("upstream-compat"));
    std::printf("\nzone coverage (ground-truth joints inside k·σ around the mean prediction)\n  horizon     k=1     k=2     k=3%s\n",
                cal ? "  calibrated" : "");
    for (int h = 0; h < int(s.coverage_by_horizon.size()); ++h) {
        std::printf("  %5.1f s  %6.3f  %6.3f  %6.3f", double(horizon_s(h)), s.coverage_by_horizon[size_t(h)][0], s.coverage_by_horizon[size_t(h)][1],
                    s.coverage_by_horizon[size_t(h)][2]);
        if (cal) std::printf("  %10.3f", s.calibrated_coverage[size_t(h)]);
        std::printf("\n");
    }
    if (v.flag("calibrate")) {
        std::vector<float> hs;
        for (int k = 0; k < n_horizons; ++k) hs.push_back(horizon_s(k));
        zone_calibration z = fit_zone_calibration(s.zone_scores, hs, v.number("target"));
        z.calibrated_on = v.args.empty() ? v.text("data") : "files";
        z.items = s.items;
        z.model = m.config.name;
        z.config_hash = info.config_hash;
        write_file_atomically(out + "/zone-calibration.json", encode_zone_calibration(z));
        std::printf("\ncalibrated zone scales (%s) -> %s/zone-calibration.json\n  horizon", z.label().c_str(), out.c_str());
        for (const auto & g : z.groups) std::printf(" %15s", g.name.c_str());
        std::printf("\n");
        for (int h = 0; h < n_horizons; ++h) {
            std::printf("  %5.1f s", double(hs[size_t(h)]));
            for (const auto & sc : z.scale) std::printf(" %15.2f", sc[size_t(h)]);
            std::printf("\n");
        }
    }
#ifdef MDMP_HAVE_RENDER
    if (!v.flag("no-plots")) {
        write_plots(out, s, m.config.name + ", " + (v.args.empty() ? v.text("data") : std::string("files")));
        std::printf("\nplots: %s/{mpjpe-by-horizon,sparsification,coverage,coverage-by-horizon}.png\n", out.c_str());
    }
#endif
    std::printf("-> %s/metrics.json, %s/per_item.csv\n", out.c_str(), out.c_str());
    return partial_exit(rows);
}

} // namespace mdmp
