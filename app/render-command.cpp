// `mdmp render`: parses the options into a render job (render/render-job.h), runs it and prints what
// it did. Registered in app/main.cpp under MDMP_HAVE_RENDER; errors are thrown and printed once by main().
#include "app/progress.h"
#include "engine/core/error.h"
#include "engine/core/option-table.h"
#include "render/render-job.h"

#include <cstdio>

using namespace mdmp;
using namespace mdmp::render;

int cmd_render(int argc, char ** argv) {
    const option_values v = parse_options(render_job_options(), argc, argv, 2);
    const render_job job = job_from_options(v);
    const bool quiet = v.flag("quiet");
    const progress_bar bar("render", quiet);
    render_callbacks cb;
    cb.on_setup = [&](const render_setup & s) {
        if (quiet) return;
        std::fprintf(stderr, "render: %s, %dx%d, MSAA %d%s\n", s.context.c_str(), s.width, s.height, s.msaa, s.msaa_why.c_str());
        std::fprintf(stderr, "render: zones: %s\n", s.transparency.c_str());
    };
    cb.on_frame = [&](int done, int total) { bar.show(done, total, format("%d/%d", done, total)); };
    const render_summary r = run_render_job(job, cb);
    if (quiet) return 0;
    if (!r.image.empty()) std::printf("%s: %s\n", r.image.c_str(), r.image_what.c_str());
    if (r.frames == 0) return 0;
    if (!job.png_dir.empty()) std::printf("%s: %d PNG frames\n", job.png_dir.c_str(), r.frames);
    if (!job.video.empty()) std::printf("%s: %d frames at %g fps (%s)\n", job.video.c_str(), r.frames, double(r.video_fps), r.codec.c_str());
    std::printf("rendered %d frames in %.2f s (%.1f frames/s)\n", r.frames, r.seconds, r.frames / r.seconds);
    return 0;
}
