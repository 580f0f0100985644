#include "engine/prediction/text-encoder.h"
#include "tests/test-util.h"

#include <nlohmann/json.hpp>

using namespace mdmp;
using namespace mdmp::test;

namespace {

const glove_encoder & encoder() {
    static glove_encoder e = glove_encoder::load(glove_encoder::default_path());
    return e;
}

double cosine(const std::vector<float> & a, const std::vector<float> & b) {
    double ab = 0, aa = 0, bb = 0;
    for (size_t i = 0; i < a.size(); ++i) ab += double(a[i]) * b[i], aa += double(a[i]) * a[i], bb += double(b[i]) * b[i];
    return ab / std::sqrt(aa * bb);
}

} // namespace

TEST(TextEncoder, MatchesThePythonReference) {
    const auto j = nlohmann::json::parse(read_bytes(fixture("glove-phrases.json")));
    for (const auto & c : j["cases"]) {
        std::vector<std::string> known;
        auto v = encoder().encode(c["text"].get<std::string>(), &known);
        ASSERT_EQ(v.size(), 100u);
        EXPECT_EQ(known, c["known"].get<std::vector<std::string>>()) << c["text"];
        const auto ref = c["vector"].get<std::vector<float>>();
        EXPECT_LE(max_abs_diff(v.data(), ref.data(), ref.size()), 1e-6f) << c["text"];
    }
}

TEST(TextEncoder, KnownPhrasesBehave) {
    const auto & e = encoder();
    EXPECT_EQ(glove_encoder::tokenize("A person's Walk-cycle, 2x!"), (std::vector<std::string>{"a", "person", "s", "walk", "cycle", "x"}));
    // Run-together names split where a capital starts a word, acronyms stay whole.
    EXPECT_EQ(glove_encoder::tokenize("JumpTwist walkFigure8 CleanedGRS GRSData ABCdef WALK"),
              (std::vector<std::string>{"jump", "twist", "walk", "figure", "cleaned", "grs", "grs", "data", "ab", "cdef", "walk"}));
    EXPECT_EQ(e.encode("JumpForward"), e.encode("jump forward"));
    // Case and punctuation do not matter; function words are dropped.
    EXPECT_EQ(e.encode("WALK!"), e.encode("walk"));
    EXPECT_EQ(e.encode("the walk"), e.encode("walk"));
    // Meaning: walking is closer to running than to fruit.
    EXPECT_GT(cosine(e.encode("a person walks"), e.encode("a person runs")), cosine(e.encode("a person walks"), e.encode("a banana")));
    EXPECT_GT(cosine(e.encode("jump"), e.encode("leap")), 0.5);
    // Unknown words only: a zero vector.
    std::vector<std::string> known;
    auto z = e.encode("qwxz zzkq", &known);
    EXPECT_TRUE(known.empty());
    EXPECT_EQ(max_abs(z.data(), z.size()), 0.0f);
}

TEST(TextEncoder, DamagedVocabulary) {
    temp_dir d;
    const char head[] = "MDMPGLV1\x02\x00\x00\x00\x04\x00\x00\x00\x01" "a";
    write_bytes(d.file("v.vocab"), std::string(head, sizeof head - 1)); // 2 words promised, 1 present
    expect_error([&] { glove_encoder::load(d.file("v.vocab")); }, {"v.vocab", "truncated"});
    write_bytes(d.file("w.vocab"), "NOTGLOVE........");
    expect_error([&] { glove_encoder::load(d.file("w.vocab")); }, {"w.vocab", "bad magic"});
    expect_error([&] { glove_encoder::load(d.file("none.vocab")); }, {"none.vocab", "cannot open"});
}
