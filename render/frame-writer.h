// The back end of the frame pipeline: read-back RGBA frames go through a bounded queue to worker threads
// that write a PNG sequence, a single PNG, or an MP4 (render/video-encoder.h: H.264 'avc1', falling back
// to 'mp4v'). Every output is written under a
// temporary name and renamed when complete; an abandoned writer removes its temporary file.
//
//   frame_writer w({frame_output::kind::video, "out.mp4", 20}, 1280, 720);
//   for (...) w.submit(std::move(rgba));   // the frame has its text (render/text-layer.h drew it in GL)
//   w.finish();                     // joins; rethrows the worker's error; renames the video into place
#pragma once
#include "engine/core/frame-rate.h"

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <mutex>
#include <string>
#include <memory>
#include <thread>
#include <vector>

namespace mdmp::render {

struct frame_output {
    enum class kind { png_sequence, png_file, video };
    kind what = kind::png_sequence;
    std::string path;           // directory (png_sequence, files frame_00000.png ...) or file
    float fps = float(default_fps); // video only
    int first_index = 0;        // number of the first PNG of a sequence
    int workers = 1;            // encoding threads for PNG sequences (videos: always 1)
    std::string pattern = "frame_%05d.png"; // PNG sequence file names: one printf integer conversion
    std::string video_preset = "ultrafast"; // x264's speed/size trade-off (render/video-encoder.h)
};

class png_encoder;
class video_encoder;

class frame_writer {
public:
    frame_writer(const frame_output & out, int width, int height);
    ~frame_writer();
    frame_writer(const frame_writer &) = delete;
    frame_writer & operator=(const frame_writer &) = delete;

    // Queues one frame (width*height*4 bytes RGBA, top row first, as renderer::read_rgba gives it); blocks while 2 frames per worker are pending.
    // Throws the worker's error if it has failed.
    void submit(std::vector<uint8_t> && rgba);
    // The same for frame `index` of a sequence (frames may be skipped: a resumed render); videos take frames in order.
    void submit(std::vector<uint8_t> && rgba, int index);
    void finish();
    // A frame buffer the workers are done with (or an empty one): read_rgba() into it and submit it, so the
    // frames of a long render reuse a few buffers instead of allocating and zeroing one each.
    std::vector<uint8_t> take_buffer();
    int frames_written() const { return written_.load(); }
    const std::string & codec() const { return codec_; } // "avc1" or "mp4v" for videos
    const std::string & video_backend() const { return video_backend_; } // video_encoder::backend()

private:
    struct job {
        std::vector<uint8_t> rgba;
        int index = 0;
    };
    void run(int worker);
    struct worker_state;
    void write(job & j, worker_state & w);

    frame_output out_;
    int width_, height_;
    std::string tmp_path_, codec_, video_backend_;
    std::vector<std::unique_ptr<worker_state>> state_; // one per worker: its PNG encoder and file buffer
    std::unique_ptr<video_encoder> video_;
    std::mutex mu_;
    std::condition_variable cv_;
    std::deque<job> queue_;
    std::vector<std::vector<uint8_t>> spare_; // written frames' buffers, for take_buffer()
    bool closing_ = false, finished_ = false;
    std::exception_ptr error_;
    std::atomic<int> written_{0};
    int submitted_ = 0;
    std::vector<std::thread> workers_;
};

} // namespace mdmp::render
