// Reads typed fields of JSON objects and records what is wrong with them under their JSON pointer
// ("/panels/2/zones/scale: must be > 0 (got -1)"), so a whole script is checked in one pass and every
// error is reported, not only the first. Unknown keys are errors too (a typo is never ignored).
//
//   issues errs;
//   object_reader o(&j["zones"], "/panels/2/zones", errs, {"stat", "scale", "joints"});
//   float k = float(o.number("scale", 2, {.min = 0, .min_exclusive = true}));
#pragma once
#include <nlohmann/json.hpp>

#include <initializer_list>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace mdmp::script {

using json = nlohmann::json;

// The errors found so far, each "POINTER: what is wrong".
struct issues {
    std::vector<std::string> lines;
    void add(const std::string & pointer, const std::string & what) { lines.push_back((pointer.empty() ? "/" : pointer) + ": " + what); }
    bool empty() const { return lines.empty(); }
};

struct limits {
    double min = -std::numeric_limits<double>::infinity();
    double max = std::numeric_limits<double>::infinity();
    bool min_exclusive = false;
};

// A JSON pointer's reference token for a key ("~" -> "~0", "/" -> "~1").
std::string pointer_token(const std::string & key);
// "a string", "an array", ... for messages.
const char * json_kind(const json & j);

class object_reader {
public:
    // `j` null: the object is absent (every field takes its default). Not an object: one error.
    object_reader(const json * j, std::string pointer, issues & errs, std::initializer_list<const char *> keys);

    bool ok() const { return obj_ != nullptr; }
    bool has(const char * key) const;
    const json * get(const char * key) const;   // nullptr when absent
    std::string at(const char * key) const { return ptr_ + "/" + pointer_token(key); }
    const std::string & pointer() const { return ptr_; }
    issues & errors() const { return errs_; }

    std::string text(const char * key, const std::string & def = "");
    bool boolean(const char * key, bool def);
    double number(const char * key, double def, const limits & l = {});
    long long integer(const char * key, long long def, const limits & l = {});
    std::optional<double> optional_number(const char * key, const limits & l = {});
    // One of `choices` ("a|b|c"); the default when absent.
    std::string choice(const char * key, const char * choices, const std::string & def);

private:
    const json * obj_ = nullptr;
    std::string ptr_;
    issues & errs_;
};

// Checks a value already fetched; each adds an error under `pointer` and returns the fallback when wrong.
double read_number(const json & j, const std::string & pointer, issues & errs, double fallback, const limits & l = {});
long long read_integer(const json & j, const std::string & pointer, issues & errs, long long fallback, const limits & l = {});
std::string read_text(const json & j, const std::string & pointer, issues & errs);

} // namespace mdmp::script
