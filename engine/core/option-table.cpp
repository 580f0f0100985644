#include "engine/core/option-table.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace mdmp {

// std::from_chars is the fast path (no copy, no locale; BVH motion data is millions of numbers). Text
// it does not take whole (a leading '+', hex, out of range) goes to strtod/strtoll, so what is accepted
// is exactly what those accept.
std::optional<double> to_number(std::string_view text) {
    if (text.empty() || std::isspace(static_cast<unsigned char>(text[0]))) return std::nullopt;
    double x = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), x);
    if (ec == std::errc() && end == text.data() + text.size()) return std::isfinite(x) ? std::optional<double>(x) : std::nullopt;
    const std::string s(text);
    char * e = nullptr;
    errno = 0;
    x = std::strtod(s.c_str(), &e);
    if (*e != '\0' || errno == ERANGE || !std::isfinite(x)) return std::nullopt;
    return x;
}

std::optional<long long> to_integer(std::string_view text) {
    if (text.empty() || std::isspace(static_cast<unsigned char>(text[0]))) return std::nullopt;
    long long x = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), x, 10);
    if (ec == std::errc() && end == text.data() + text.size()) return x;
    const std::string s(text);
    char * e = nullptr;
    errno = 0;
    x = std::strtoll(s.c_str(), &e, 10);
    if (*e != '\0' || errno == ERANGE) return std::nullopt;
    return x;
}

namespace {

const option_spec * find_spec(const option_table & t, const std::string & name) {
    for (const auto & o : t.options)
        if (name == o.name) return &o;
    return nullptr;
}

std::string choice_list(const char * choices) {
    std::string s = choices;
    for (size_t p = 0; (p = s.find('|', p)) != std::string::npos;) s.replace(p, 1, ", "), p += 2;
    return s;
}

bool is_choice(const char * choices, const std::string & v) {
    const std::string s = choices;
    size_t p = 0;
    while (p <= s.size()) {
        const size_t q = std::min(s.find('|', p), s.size());
        if (s.compare(p, q - p, v) == 0 && v.size() == q - p) return true;
        p = q + 1;
    }
    return false;
}

std::string range_text(const option_spec & o) {
    const bool lo = std::isfinite(o.min), hi = std::isfinite(o.max);
    if (lo && hi && !o.min_exclusive) return format("%g..%g", o.min, o.max);
    if (lo && hi) return format("> %g, <= %g", o.min, o.max);
    if (lo) return format("%s %g", o.min_exclusive ? ">" : ">=", o.min);
    if (hi) return format("<= %g", o.max);
    return "";
}

void check_range(const option_spec & o, double x, const std::string & subject, const std::string & text) {
    const bool below = o.min_exclusive ? !(x > o.min) : x < o.min;
    if (!below && !(x > o.max)) return;
    if (std::isfinite(o.min) && std::isfinite(o.max) && !o.min_exclusive)
        fail_usage("%s: must be in %g..%g (got %s)", subject.c_str(), o.min, o.max, text.c_str());
    const std::string bound = below ? format("%s %g", o.min_exclusive ? ">" : ">=", o.min) : format("<= %g", o.max);
    fail_usage("%s: must be %s (got %s)", subject.c_str(), bound.c_str(), text.c_str());
}

// One value from its text, checked; `subject` is "--name" or the JSON pointer.
option_value parse_value(const option_spec & o, const std::string & text, const std::string & subject) {
    option_value v;
    v.set = true;
    v.text = text;
    switch (o.type) {
    case option_type::flag:
        v.number = 1;
        break;
    case option_type::integer: {
        const auto x = to_integer(text);
        if (!x) fail_usage("%s: '%s' is not an integer", subject.c_str(), text.c_str());
        check_range(o, double(*x), subject, text);
        v.number = double(*x);
        break;
    }
    case option_type::number: {
        const auto x = to_number(text);
        if (!x) fail_usage("%s: '%s' is not a number", subject.c_str(), text.c_str());
        check_range(o, *x, subject, text);
        v.number = *x;
        break;
    }
    case option_type::string:
        break;
    case option_type::choice:
        if (!is_choice(o.choices, text)) fail_usage("%s: '%s' is not one of %s", subject.c_str(), text.c_str(), choice_list(o.choices).c_str());
        break;
    case option_type::int_list: {
        size_t p = 0;
        while (p <= text.size()) {
            const size_t q = std::min(text.find(',', p), text.size());
            const std::string item = text.substr(p, q - p);
            const auto x = to_integer(item);
            if (!x) fail_usage("%s: '%s' is not a comma-separated list of integers", subject.c_str(), text.c_str());
            check_range(o, double(*x), subject, item);
            v.ints.push_back(int(*x));
            p = q + 1;
        }
        break;
    }
    }
    return v;
}

option_values with_defaults(const option_table & t) {
    option_values v;
    for (const auto & o : t.options) {
        option_value d;
        if (o.default_text) d = parse_value(o, o.default_text, std::string("default of --") + o.name);
        if (o.type == option_type::flag) d = {};
        v.values[o.name] = d;
    }
    return v;
}

void check_arg_count(const option_table & t, const option_values & v, const std::string & where) {
    const int n = int(v.args.size());
    if (n > t.max_args) {
        if (t.max_args == 0) fail_usage("%sunexpected argument '%s' (see 'mdmp %s --help')", where.c_str(), v.args[size_t(n - 1)].c_str(), t.command);
        fail_usage("%sunexpected argument '%s': expected %s (see 'mdmp %s --help')", where.c_str(), v.args[size_t(t.max_args)].c_str(), t.args, t.command);
    }
    if (n < t.min_args) fail_usage("%smissing %s (see 'mdmp %s --help')", where.c_str(), t.args, t.command);
}

} // namespace

const option_value & option_values::get(const std::string & name) const {
    const auto it = values.find(name);
    if (it == values.end()) throw std::logic_error("option --" + name + " is not in the table");
    return it->second;
}

const option_value & option_values::set_value(const std::string & name) const {
    const option_value & v = get(name);
    if (!v.set) throw std::logic_error("option --" + name + " has no value and no default");
    return v;
}

long long option_values::integer(const std::string & name) const { return (long long) set_value(name).number; }
double option_values::number(const std::string & name) const { return set_value(name).number; }
const std::string & option_values::text(const std::string & name) const { return get(name).text; }
const std::vector<int> & option_values::ints(const std::string & name) const { return get(name).ints; }

std::optional<long long> option_values::given_integer(const std::string & name) const {
    const option_value & v = get(name);
    return v.given ? std::optional<long long>((long long) v.number) : std::nullopt;
}

std::optional<double> option_values::given_number(const std::string & name) const {
    const option_value & v = get(name);
    return v.given ? std::optional<double>(v.number) : std::nullopt;
}

option_values parse_options(const option_table & t, int argc, char ** argv, int first) {
    option_values v = with_defaults(t);
    for (int i = first; i < argc; ++i) {
        const std::string a = argv[i];
        if (a.size() < 3 || a.compare(0, 2, "--") != 0) {
            v.args.push_back(a);
            continue;
        }
        std::string key = a.substr(2), val;
        const size_t eq = key.find('=');
        const bool inline_value = eq != std::string::npos;
        if (inline_value) val = key.substr(eq + 1), key = key.substr(0, eq);
        const option_spec * o = find_spec(t, key);
        if (!o) fail_usage("unknown option --%s (see 'mdmp %s --help')", key.c_str(), t.command);
        const std::string subject = "--" + key;
        if (o->type == option_type::flag) {
            if (inline_value) fail_usage("%s: takes no value (got '%s')", subject.c_str(), val.c_str());
        } else if (!inline_value) {
            if (i + 1 >= argc) fail_usage("%s: needs a value%s%s", subject.c_str(), o->value_name ? " " : "", o->value_name ? o->value_name : "");
            val = argv[++i];
        }
        option_value x = parse_value(*o, val, subject);
        x.given = true;
        v.values[key] = std::move(x);
    }
    check_arg_count(t, v, "");
    return v;
}

option_values parse_options(const option_table & t, const std::vector<std::string> & args) {
    std::vector<char *> argv;
    for (const auto & a : args) argv.push_back(const_cast<char *>(a.c_str()));
    return parse_options(t, int(argv.size()), argv.data(), 0);
}

option_values options_from_json(const option_table & t, const nlohmann::json & obj, const std::string & pointer) {
    if (!obj.is_object()) fail_usage("%s: must be a JSON object", pointer.empty() ? "/" : pointer.c_str());
    option_values v = with_defaults(t);
    std::vector<std::string> args(t.json_args.size());
    for (const auto & [key, j] : obj.items()) {
        const std::string subject = pointer + "/" + key;
        bool positional = false;
        for (size_t k = 0; k < t.json_args.size(); ++k)
            if (key == t.json_args[k]) {
                if (!j.is_string()) fail_usage("%s: must be a string", subject.c_str());
                args[k] = j.get<std::string>();
                positional = true;
            }
        if (positional) continue;
        const option_spec * o = find_spec(t, key);
        if (!o) fail_usage("%s: unknown key (see 'mdmp %s --help')", subject.c_str(), t.command);
        std::string text;
        switch (o->type) {
        case option_type::flag:
            if (!j.is_boolean()) fail_usage("%s: must be true or false", subject.c_str());
            if (!j.get<bool>()) continue; // false: as if absent
            break;
        case option_type::integer:
            if (!j.is_number_integer()) fail_usage("%s: must be an integer", subject.c_str());
            text = j.dump();
            break;
        case option_type::number:
            if (!j.is_number()) fail_usage("%s: must be a number", subject.c_str());
            text = j.dump();
            break;
        case option_type::string:
        case option_type::choice:
            if (!j.is_string()) fail_usage("%s: must be a string", subject.c_str());
            text = j.get<std::string>();
            break;
        case option_type::int_list:
            if (!j.is_array() || j.empty()) fail_usage("%s: must be a non-empty array of integers", subject.c_str());
            for (const auto & e : j) {
                if (!e.is_number_integer()) fail_usage("%s: must be a non-empty array of integers", subject.c_str());
                if (!text.empty()) text += ',';
                text += e.dump();
            }
            break;
        }
        option_value x = parse_value(*o, text, subject);
        x.given = true;
        v.values[key] = std::move(x);
    }
    // Positional keys present, in order; a missing one counts as missing.
    for (const auto & a : args) {
        if (a.empty()) break;
        v.args.push_back(a);
    }
    if (int(v.args.size()) < t.min_args) fail_usage("%s: missing key \"%s\"", pointer.empty() ? "/" : pointer.c_str(), t.json_args.at(v.args.size()));
    return v;
}

std::string usage_text(const option_table & t) {
    std::string s = format("usage: mdmp %s%s%s%s\n", t.command, *t.args ? " " : "", t.args, t.options.empty() ? "" : " [options]");
    if (*t.summary) s += format("  %s\n", t.summary);
    if (!t.options.empty()) s += "\noptions:\n";
    constexpr size_t help_column = 30;
    for (const auto & o : t.options) {
        std::string left = format("  --%s", o.name);
        if (o.type != option_type::flag) left += format(" %s", o.value_name ? o.value_name : o.choices ? o.choices : "VALUE");
        left += left.size() + 2 <= help_column ? std::string(help_column - left.size(), ' ') : "  ";
        std::string extra;
        if (o.default_help) extra = format("default: %s", o.default_help);
        else if (o.default_text && o.type != option_type::flag) extra = format("default %s", o.default_text);
        if (o.type == option_type::choice && o.value_name) extra += (extra.empty() ? "" : "; ") + choice_list(o.choices);
        const std::string range = o.type == option_type::integer || o.type == option_type::number || o.type == option_type::int_list ? range_text(o) : "";
        if (!range.empty()) extra += (extra.empty() ? "" : "; ") + range;
        s += left + o.help + (extra.empty() ? "" : " (" + extra + ")") + "\n";
    }
    if (t.footer) s += format("\n%s", t.footer);
    return s;
}

} // namespace mdmp
