#include "script/json-reader.h"

#include "engine/core/error.h"

#include <cmath>
#include <cstring>

namespace mdmp::script {

std::string pointer_token(const std::string & key) {
    std::string out;
    for (char c : key) {
        if (c == '~') out += "~0";
        else if (c == '/') out += "~1";
        else out += c;
    }
    return out;
}

const char * json_kind(const json & j) {
    switch (j.type()) {
    case json::value_t::null: return "null";
    case json::value_t::object: return "an object";
    case json::value_t::array: return "an array";
    case json::value_t::string: return "a string";
    case json::value_t::boolean: return "a boolean";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned: return "an integer";
    case json::value_t::number_float: return "a number";
    default: return "an unsupported value";
    }
}

namespace {

std::string range_text(const limits & l) {
    const bool lo = std::isfinite(l.min), hi = std::isfinite(l.max);
    if (lo && hi && !l.min_exclusive) return mdmp::format("must be in %g..%g", l.min, l.max);
    std::string s;
    if (lo) s = mdmp::format("must be %s %g", l.min_exclusive ? ">" : ">=", l.min);
    if (hi) s += (s.empty() ? "must be <= " : " and <= ") + mdmp::format("%g", l.max);
    return s;
}

bool in_range(double v, const limits & l) {
    if (l.min_exclusive ? !(v > l.min) : !(v >= l.min)) return false;
    return v <= l.max;
}

} // namespace

double read_number(const json & j, const std::string & p, issues & errs, double fallback, const limits & l) {
    if (!j.is_number()) {
        errs.add(p, mdmp::format("expected a number, got %s", json_kind(j)));
        return fallback;
    }
    const double v = j.get<double>();
    if (!in_range(v, l)) {
        errs.add(p, range_text(l) + mdmp::format(" (got %g)", v));
        return fallback;
    }
    return v;
}

long long read_integer(const json & j, const std::string & p, issues & errs, long long fallback, const limits & l) {
    if (!j.is_number_integer() && !(j.is_number_float() && std::floor(j.get<double>()) == j.get<double>() && std::fabs(j.get<double>()) < 1e15)) {
        errs.add(p, mdmp::format("expected an integer, got %s", j.is_number() ? mdmp::format("%g", j.get<double>()).c_str() : json_kind(j)));
        return fallback;
    }
    const double v = j.get<double>();
    if (!in_range(v, l)) {
        errs.add(p, range_text(l) + mdmp::format(" (got %g)", v));
        return fallback;
    }
    return (long long)v;
}

std::string read_text(const json & j, const std::string & p, issues & errs) {
    if (!j.is_string()) {
        errs.add(p, mdmp::format("expected a string, got %s", json_kind(j)));
        return "";
    }
    return j.get<std::string>();
}

object_reader::object_reader(const json * j, std::string pointer, issues & errs, std::initializer_list<const char *> keys)
    : ptr_(std::move(pointer)), errs_(errs) {
    if (!j) return;
    if (!j->is_object()) {
        errs_.add(ptr_, mdmp::format("expected an object, got %s", json_kind(*j)));
        return;
    }
    obj_ = j;
    for (auto it = j->begin(); it != j->end(); ++it) {
        bool known = false;
        for (const char * k : keys) known = known || it.key() == k;
        if (known) continue;
        std::string list;
        for (const char * k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
        errs_.add(ptr_ + "/" + pointer_token(it.key()), "unknown key (known here: " + list + ")");
    }
}

bool object_reader::has(const char * key) const { return obj_ && obj_->contains(key); }

const json * object_reader::get(const char * key) const {
    if (!obj_) return nullptr;
    auto it = obj_->find(key);
    return it == obj_->end() ? nullptr : &*it;
}

std::string object_reader::text(const char * key, const std::string & def) {
    const json * v = get(key);
    return v ? read_text(*v, at(key), errs_) : def;
}

bool object_reader::boolean(const char * key, bool def) {
    const json * v = get(key);
    if (!v) return def;
    if (!v->is_boolean()) {
        errs_.add(at(key), mdmp::format("expected true or false, got %s", json_kind(*v)));
        return def;
    }
    return v->get<bool>();
}

double object_reader::number(const char * key, double def, const limits & l) {
    const json * v = get(key);
    return v ? read_number(*v, at(key), errs_, def, l) : def;
}

long long object_reader::integer(const char * key, long long def, const limits & l) {
    const json * v = get(key);
    return v ? read_integer(*v, at(key), errs_, def, l) : def;
}

std::optional<double> object_reader::optional_number(const char * key, const limits & l) {
    const json * v = get(key);
    if (!v) return std::nullopt;
    const size_t before = errs_.lines.size();
    const double x = read_number(*v, at(key), errs_, 0, l);
    if (errs_.lines.size() != before) return std::nullopt;
    return x;
}

std::string object_reader::choice(const char * key, const char * choices, const std::string & def) {
    const json * v = get(key);
    if (!v) return def;
    const std::string s = read_text(*v, at(key), errs_);
    if (!v->is_string()) return def;
    const std::string all = std::string("|") + choices + "|";
    if (s.empty() || s.find('|') != std::string::npos || all.find("|" + s + "|") == std::string::npos) {
        std::string list;
        for (const char * c = choices; *c; ++c) list += *c == '|' ? std::string(", ") : std::string(1, *c);
        errs_.add(at(key), "'" + s + "' is not one of " + list);
        return def;
    }
    return s;
}

} // namespace mdmp::script
