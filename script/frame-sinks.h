// Where the frames of a scripted render go: the PNG sequences, the videos (with the PNG frame cache
// that lets a killed render resume), the contact sheets. With `resume`, a frame whose PNG a previous
// run completed is read back instead of drawn, and outputs already complete are kept.
//
//   frame_sinks out(s, opts, n_frames);
//   for (int i = 0; i < n_frames; ++i) {
//       if (!out.needed(i)) continue;
//       if (!out.reuse(i, rgba)) draw(i, rgba);
//       out.deliver(i, std::move(rgba));
//   }
//   out.finish();
#pragma once
#include "render/frame-writer.h"
#include "script/script-render.h"
#include "script/script.h"

#include <memory>
#include <string>
#include <vector>

namespace mdmp::script {

class frame_sinks {
public:
    // Removes the temporaries of killed runs from the output folders and opens every writer.
    frame_sinks(const script & s, const render_options & o, int frames);
    ~frame_sinks();
    frame_sinks(const frame_sinks &) = delete;
    frame_sinks & operator=(const frame_sinks &) = delete;

    bool needed(int index) const;                         // some output still lacks this frame
    bool reuse(int index, std::vector<uint8_t> & rgba) const; // the frame from a complete PNG of a previous run
    void deliver(int index, std::vector<uint8_t> && rgba);
    // A buffer a writer is done with (empty when none is): frames are painted into it, not into new memory.
    std::vector<uint8_t> take_buffer();
    void finish();                                        // videos renamed into place, the cache removed, sheets written

private:
    struct sheet;
    std::string png_path(const output_spec & out, int index) const;
    bool png_done(const output_spec & out, int index) const;

    const script & s_;
    render_options o_;
    std::vector<const output_spec *> pngs_, videos_;
    output_spec cache_{};                                 // the videos' frame cache (path "" : none)
    std::vector<std::unique_ptr<render::frame_writer>> png_w_, video_w_;
    std::unique_ptr<render::frame_writer> cache_w_;
    std::vector<std::unique_ptr<sheet>> sheets_;
};

// A PNG sequence's file name for a frame ("frame_%05d.png" -> "frame_00012.png").
std::string png_name(const output_spec & o, int index);

} // namespace mdmp::script
