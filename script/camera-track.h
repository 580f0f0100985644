// The camera of a panel at a moment of the video: a preset (framing the clip, following its root or
// orbiting it) and, when the script gives keyframes, the preset's view moved through them (azimuth,
// elevation, distance, target; smoothstep or linear between keyframes). Linked panels share one camera
// and one framing: the union of their clips.
//
//   framing f = frame_clips({&clip_a, &clip_b}, opt);
//   camera_desc cam = camera_at(spec, f, 2.5 /*s*/, 60 /*clip frame*/, 16.0f / 9);
#pragma once
#include "render/build-scene.h"
#include "script/script.h"

#include <vector>

namespace mdmp::script {

struct framing {
    render::vec3 center{};                  // a sphere holding every drawn joint (and zone) of the clips
    float radius = 1;
    const render::clip * follow = nullptr;  // the clip whose root the follow preset aims at
    render::scene_options follow_opt;       // which skeleton of it (mean or repetition)
    float pose_radius = 1;                  // largest distance of a joint from its root
    int frames = 1;                         // the followed clip's frames (orbit: half a turn over them)
};

framing frame_clips(const std::vector<const render::clip *> & clips, const render::scene_options & follow_opt);

render::camera_desc camera_at(const camera_spec & c, const framing & f, double t_s, int clip_frame, float aspect);

} // namespace mdmp::script
