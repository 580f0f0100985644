// mdmp: command-line front end. Subcommands are plain functions in a table, as in ninja's tools; each
// has one option table (engine/core/option-table.h) that parses its options and prints its --help.
// Exit codes: 0 success, 1 the work failed, 2 usage error, 3 partial batch (docs/cli.md).
#include "app/commands.h"
#include "engine/core/error.h"
#include "engine/core/option-table.h"
#include "engine/network/gemm.h"

#include <cstdio>
#include <cstring>
#include <string>

#ifdef MDMP_HAVE_RENDER
#include "render/render-job.h"
int cmd_render(int argc, char ** argv); // app/render-command.cpp: `mdmp render`
const mdmp::option_table & render_script_options(); // its script form
#endif

#ifndef MDMP_VERSION
#error "MDMP_VERSION comes from the CMake project version (app/CMakeLists.txt)"
#endif

using namespace mdmp;

namespace {

constexpr int exit_success = 0, exit_failure = 1, exit_usage = 2;

int cmd_help(int argc, char ** argv);

const option_table & help_options() {
    static const option_table t{.command = "help", .args = "[COMMAND]", .min_args = 0, .max_args = 1,
                                .summary = "lists the commands, or prints the options of one (as 'mdmp COMMAND --help')"};
    return t;
}

struct command {
    const char * name;
    const char * help;
    int (*run)(int, char **);
    const option_table & (*options)();
    const option_table & (*more_options)() = nullptr; // a second form of the command (mdmp render SCRIPT.json)
};

std::string command_usage(const struct command & c);

const command commands[] = {
    {"info", "describe a model (or the built-in one), results or motion file", cmd_info, info_options},
    {"convert", "convert motion between BVH, joint positions and HumanML3D features", cmd_convert, convert_options},
#ifdef MDMP_HAVE_RENDER
    {"render", "render a results file, or a JSON script of panels and outputs, to PNG frames, MP4s, strips (headless)", ::cmd_render,
     render::render_job_options, ::render_script_options},
#endif
    {"predict", "predict futures with uncertainty from an observed motion -> results.npz", cmd_predict, predict_options},
#ifdef MDMP_HAVE_VIEWER
    {"view", "open the viewer window (timeline, layers, zones, live prediction); headless without a display", cmd_view, view_options},
#endif
    {"eval", "evaluate a model over a data set: metrics, baselines, calibrated zones, plots", cmd_eval, eval_options_table},
    {"sample", "run the raw diffusion sampler on a feature-vector motion (.npy)", cmd_sample, sample_options},
    {"help", "list the commands, or 'mdmp help COMMAND' for one command's options", cmd_help, help_options},
};

std::string command_usage(const command & c) {
    std::string u = usage_text(c.options());
    if (c.more_options) {
        u += '\n';
        u += usage_text(c.more_options());
    }
    return u;
}

const command * find_command(const std::string & name) {
    for (const auto & c : commands)
        if (name == c.name) return &c;
    return nullptr;
}

void print_commands(FILE * to) {
    std::fprintf(to, "usage: mdmp COMMAND [options]    (mdmp help COMMAND, mdmp COMMAND --help: its options)\n\ncommands:\n");
    for (const auto & c : commands) std::fprintf(to, "  %-8s %s\n", c.name, c.help);
    std::fprintf(to, "\nmdmp --version: the version and the BLAS core. Exit codes: 0 success, 1 the work failed, 2 usage error, 3 partial (a batch\n"
                     "finished its good items and named each bad one).\n");
    std::fprintf(to, "mdmp %s, docs in docs/cli.md\n", MDMP_VERSION);
}

int cmd_help(int argc, char ** argv) {
    const option_values v = parse_options(help_options(), argc, argv, 2);
    if (v.args.empty()) {
        print_commands(stdout);
        return exit_success;
    }
    const command * c = find_command(v.args[0]);
    if (!c) fail_usage("unknown command '%s' (see 'mdmp help')", v.args[0].c_str());
    std::printf("%s", command_usage(*c).c_str());
    return exit_success;
}

bool asks_for_help(int argc, char ** argv) {
    for (int i = 2; i < argc; ++i)
        if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) return true;
    return false;
}

} // namespace

int main(int argc, char ** argv) {
    // The engine runs OpenBLAS in its own threads; the worker OpenBLAS started at load would otherwise spin
    // on a core while the command starts up.
    blas_use_caller_threads();
    if (argc < 2) {
        print_commands(stderr);
        return exit_usage;
    }
    const std::string name = argv[1];
    if (name == "--version" || name == "version") {
        std::printf("mdmp %s (OpenBLAS core %s)\n", MDMP_VERSION, blas_core_name());
        return exit_success;
    }
    if (name == "--help" || name == "-h") {
        print_commands(stdout);
        return exit_success;
    }
    const command * c = find_command(name);
    if (!c) {
        std::fprintf(stderr, "mdmp: unknown command '%s' (see 'mdmp help')\n", name.c_str());
        return exit_usage;
    }
    if (asks_for_help(argc, argv)) {
        std::printf("%s", command_usage(*c).c_str());
        return exit_success;
    }
    // One line per error; a script reports every wrong field at once.
    auto print_error = [&](const char * what) {
        const std::string m = what;
        for (size_t a = 0; a <= m.size();) {
            const size_t b = std::min(m.find('\n', a), m.size());
            std::fprintf(stderr, "mdmp %s: error: %s\n", c->name, m.substr(a, b - a).c_str());
            a = b + 1;
        }
    };
    try {
        return c->run(argc, argv);
    } catch (const usage_error & e) {
        print_error(e.what());
        return exit_usage;
    } catch (const std::exception & e) {
        print_error(e.what());
        return exit_failure;
    }
}
