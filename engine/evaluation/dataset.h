// Motion datasets: a HumanML3D-layout folder and the CMU 22-joint corpus (cmu22.npz + index.json).
#pragma once
#include <string>
#include <vector>

namespace mdmp {

// One caption line of a HumanML3D texts/NAME.txt: "caption#tokens#from#to".
struct caption {
    std::string text;
    std::vector<std::string> tokens; // "word/POS"
    float from = 0, to = 0;          // seconds; 0, 0 = the whole clip
};

class humanml3d_folder {
public:
    explicit humanml3d_folder(const std::string & dir); // throws naming the folder and what is missing
    const std::string & dir() const { return dir_; }
    // Names listed in train.txt / val.txt / test.txt (empty when that file is absent).
    std::vector<std::string> split(const std::string & name) const;
    std::vector<float> features(const std::string & name, int & frames) const; // new_joint_vecs/NAME.npy [T, 263]
    std::vector<float> joints(const std::string & name, int & frames) const;   // new_joints/NAME.npy [T, 22, 3]
    std::vector<caption> captions(const std::string & name) const;             // texts/NAME.txt
    const std::vector<float> & mean() const { return mean_; }                  // Mean.npy [263]
    const std::vector<float> & std() const { return std_; }                    // Std.npy [263]

private:
    std::string dir_;
    std::vector<float> mean_, std_;
};

std::vector<caption> parse_captions(const std::string & text, const std::string & where);

struct corpus_clip {
    std::string id, text, split;
    int subject = 0, trial = 0, frames = 0;
    int64_t offset = 0; // first frame in the archive
};

class cmu22_corpus {
public:
    explicit cmu22_corpus(const std::string & dir); // reads cmu22.npz and index.json
    const std::vector<corpus_clip> & clips() const { return clips_; }
    int find(const std::string & id) const;                      // -1 when absent
    std::vector<float> positions(int clip) const;                // [T, 22, 3] metres, Y up
    // Windows of `length` frames every `stride` frames, as start frames.
    std::vector<int> windows(int clip, int length, int stride) const;
    int fps() const { return fps_; }

private:
    std::vector<corpus_clip> clips_;
    std::vector<int16_t> mm_; // [N_total, 22, 3]
    int fps_ = 20;
};

} // namespace mdmp
