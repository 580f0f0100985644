// The offline text-encoder fallback: mean-pooled GloVe word vectors (assets/text/glove-100d.vocab,
// made by tools/text/make_glove_vocab.py). Model configs name it "glove-mean-100d".
#pragma once
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace mdmp {

inline constexpr const char * glove_encoder_name = "glove-mean-100d";

struct glove_encoder {
    int dim = 0;
    std::unordered_map<std::string, int> index;
    std::vector<float> scale;   // per word
    std::vector<int8_t> q;      // [words, dim]

    // Throws naming the file on a missing or damaged vocabulary.
    static glove_encoder load(const std::string & path);
    // From the file's bytes (e.g. compiled into the binary); `path` names them in messages.
    static glove_encoder parse(std::string_view bytes, const std::string & path);
    // The default vocabulary: $MDMP_ASSETS/text/glove-100d.vocab, else the source tree's assets/.
    static std::string default_path();

    // Splits on anything that is not a letter and where a capital starts a word ("JumpTwist"),
    // lower-cases, drops a few function words, and averages the vectors of the known words. `known`
    // (optional) receives the words used; no known word gives a zero vector.
    std::vector<float> encode(const std::string & text, std::vector<std::string> * known = nullptr) const;
    static std::vector<std::string> tokenize(const std::string & text);
};

} // namespace mdmp
