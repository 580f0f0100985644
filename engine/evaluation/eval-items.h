// What `mdmp eval` runs on: a list of items (one window of observed + future motion each, in the
// model's features) from the CMU corpus (cmu22:SPLIT), a HumanML3D folder (DIR[:SPLIT]) or motion files.
// Listing is cheap; an item's features are made when it is loaded, so a bad item fails alone.
#pragma once
#include "engine/network/model.h"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace mdmp {

// upstream: HumanML3D's test protocol (Text2MotionDatasetV2 as eval_mpjpe.py uses it): clips of 40..199
// frames sorted by length, the last `upstream_subset`, a random caption, a length cut to a multiple of 4
// (one in three 4 frames shorter) at a random start.
enum class window_choice { first, random, upstream };

struct eval_item {
    std::string id, text;
    std::vector<float> features; // [frames, F], not normalised
    int frames = 0;              // at most the model's N
};

struct eval_data_options {
    std::string spec;                       // "cmu22:test", "DIR[:split]" or a file
    std::vector<std::string> files;         // further files (spec is the first)
    std::string corpus_dir;                 // the CMU corpus (cmu22.npz, index.json) for cmu22:SPLIT
    window_choice windows = window_choice::first;
    uint64_t seed = 10;                     // random windows (and HumanML3D captions) draw from seed + 1
    int upstream_subset = 4288;             // upstream windows: the last items by length (eval_mpjpe.py's 67 batches of 64)
};

struct eval_items {
    std::string description;                // "cmu22:test (249 clips)"
    std::vector<std::string> ids;           // one per item, in order
    std::function<eval_item(size_t)> load;  // throws mdmp::error naming the item

    size_t size() const { return ids.size(); }
};

// cmu22: the split's clips with at least P + 10 feature frames (as tools/train/evaluate.py), features by
// the project's extraction (tools/train/prepare_cmu22.py), the clip's first window of N frames or one at
// a random start. HumanML3D: the split's names (test.txt), new_joint_vecs features, the first caption of
// texts/ (random: a random caption and window). Files: loaded as mdmp predict loads its input, no text.
eval_items list_eval_items(const mdmp_model & model, const eval_data_options & opt);

// Items i with i % n == k (--shard k+1/n).
std::vector<size_t> shard_indices(size_t items, int shard, int shards);

} // namespace mdmp
