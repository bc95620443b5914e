#pragma once
// Strict reading of TOML tables with toml++: every error names the file, the line and the dotted
// key. Shared by the actuator sidecar (model), case files (problem) and study files (study).
#include <charconv>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "model/errors.hpp"
#include "model/input_file.hpp"

namespace motopt::toml_util {

/// "FILE:LINE: key 'a.b': " prefix for an error about a node.
inline std::string where(const std::string& file, const toml::node* node, const std::string& key) {
  std::string s = file;
  if (node && node->source().begin.line > 0) s += ":" + std::to_string(node->source().begin.line);
  s += ": key '" + key + "'";
  return s;
}

/// The InputError "FILE:LINE: key 'KEY': PROBLEM" about a node (its line when it has one).
inline InputError key_error(const std::string& file, const toml::node* node, const std::string& key,
                            const std::string& problem) {
  const int line = node && node->source().begin.line > 0 ? static_cast<int>(node->source().begin.line) : 0;
  return InputError(file, line, key, problem);
}

/// A toml++ syntax error in `path` as InputError "PATH:LINE:COL: TOML syntax error: message".
inline TomlSyntaxError syntax_error(const std::string& path, const toml::parse_error& e) {
  const auto& b = e.source().begin;
  return TomlSyntaxError(path, static_cast<int>(b.line), "", "TOML syntax error: " + std::string(e.description()),
                    static_cast<int>(b.column));
}

/// Largest input file read (cases, studies, sidecars are a few kB): /dev/zero must not exhaust memory.
inline constexpr std::size_t kMaxInputFileBytes = 64u << 20;

/// The whole text of `path` (read_input_file: missing, folder, device, unreadable, NUL bytes or
/// more than kMaxInputFileBytes are InputErrors naming it).
inline std::string read_text_file(const std::string& path) {
  return read_input_file(path, "file", kMaxInputFileBytes);
}

/// Parses TOML text read from `path` (nodes remember `path` and their lines); a syntax error
/// becomes InputError "PATH:LINE:COL: message".
inline toml::table parse_text(const std::string& text, const std::string& path) {
  try {
    return toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    throw syntax_error(path, e);
  }
}

/// Parses a TOML file: unreadable (read_text_file), a syntax error "FILE:LINE:COL: message", or
/// no key at all (an empty file: every motopt file needs some) are InputErrors naming it. The
/// file's text goes to `text_out` when given.
inline toml::table parse_file(const std::string& path, std::string* text_out = nullptr) {
  std::string text = read_text_file(path);
  toml::table t = parse_text(text, path);
  if (t.empty()) throw InputError(path + ": empty file (no TOML keys)");
  if (text_out) *text_out = std::move(text);
  return t;
}

/// Rejects keys of `table` not in `allowed`.
inline void check_keys(const std::string& file, const toml::table& table, const std::string& prefix,
                       const std::set<std::string>& allowed) {
  for (const auto& [k, v] : table) {
    const std::string key(k.str());
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw key_error(file, &v, prefix + key, "unknown key (expected one of: " + list + ")");
    }
  }
}

/// A finite number (integers accepted). Throws naming the key when absent, of another type or
/// not finite.
inline double get_number(const std::string& file, const toml::table& t, const std::string& prefix,
                         const std::string& key) {
  const toml::node* n = t.get(key);
  if (!n) throw key_error(file, &t, prefix + key, "missing");
  double v;
  if (auto d = n->as_floating_point()) v = d->get();
  else if (auto i = n->as_integer()) v = static_cast<double>(i->get());
  else throw key_error(file, n, prefix + key, "expected a number");
  if (!std::isfinite(v)) throw key_error(file, n, prefix + key, "not a finite number");
  return v;
}

inline double get_number_or(const std::string& file, const toml::table& t, const std::string& prefix,
                            const std::string& key, double fallback) {
  return t.contains(key) ? get_number(file, t, prefix, key) : fallback;
}

/// Shortest text that reads back as `x` ("1e+300", "0.1"); "nan", "inf", "-inf" otherwise.
inline std::string number_text(double x) {
  if (std::isnan(x)) return "nan";  // std::to_chars writes a negative NaN "-nan"
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

/// An integer in [lo, hi], range-checked on the file's 64-bit value before it is narrowed to int
/// (a float with an integral value, such as 7.0, is accepted). Throws naming the key otherwise:
/// "FILE:LINE: key 'motion.npj': must be an integer in [6, 200], got 4294967303".
inline int get_int_in(const std::string& file, const toml::table& t, const std::string& prefix,
                      const std::string& key, int lo, int hi) {
  const toml::node* n = t.get(key);
  if (!n) throw key_error(file, &t, prefix + key, "missing");
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  std::string got;
  if (auto i = n->as_integer()) {
    if (i->get() >= lo && i->get() <= hi) return static_cast<int>(i->get());
    got = std::to_string(i->get());
  } else if (auto d = n->as_floating_point()) {
    const double x = d->get();
    if (x == std::floor(x) && x >= lo && x <= hi) return static_cast<int>(x);  // NaN fails every comparison
    got = number_text(x);
  } else {
    throw key_error(file, n, prefix + key, "expected an integer in " + range);
  }
  throw key_error(file, n, prefix + key, "must be an integer in " + range + ", got " + got);
}

inline int get_int_in_or(const std::string& file, const toml::table& t, const std::string& prefix,
                         const std::string& key, int lo, int hi, int fallback) {
  return t.contains(key) ? get_int_in(file, t, prefix, key, lo, hi) : fallback;
}

inline std::string get_string(const std::string& file, const toml::table& t, const std::string& prefix,
                              const std::string& key) {
  const toml::node* n = t.get(key);
  if (!n) throw key_error(file, &t, prefix + key, "missing");
  if (auto s = n->as_string()) return s->get();
  throw key_error(file, n, prefix + key, "expected a string");
}

inline std::string get_string_or(const std::string& file, const toml::table& t, const std::string& prefix,
                                 const std::string& key, const std::string& fallback) {
  return t.contains(key) ? get_string(file, t, prefix, key) : fallback;
}

inline bool get_bool_or(const std::string& file, const toml::table& t, const std::string& prefix,
                        const std::string& key, bool fallback) {
  const toml::node* n = t.get(key);
  if (!n) return fallback;
  if (auto b = n->as_boolean()) return b->get();
  throw key_error(file, n, prefix + key, "expected true or false");
}

inline const toml::table& get_table(const std::string& file, const toml::table& t, const std::string& prefix,
                                    const std::string& key) {
  const toml::node* n = t.get(key);
  if (!n) throw key_error(file, &t, prefix + key, "missing table");
  if (auto tt = n->as_table()) return *tt;
  throw key_error(file, n, prefix + key, "expected a table");
}

/// A list of finite numbers.
inline std::vector<double> get_number_list(const std::string& file, const toml::table& t,
                                           const std::string& prefix, const std::string& key) {
  const toml::node* n = t.get(key);
  if (!n) throw key_error(file, &t, prefix + key, "missing");
  const toml::array* a = n->as_array();
  if (!a) throw key_error(file, n, prefix + key, "expected a list of numbers");
  std::vector<double> out;
  for (const auto& e : *a) {
    double v;
    if (auto d = e.as_floating_point()) v = d->get();
    else if (auto i = e.as_integer()) v = static_cast<double>(i->get());
    else throw key_error(file, &e, prefix + key, "expected a list of numbers");
    if (!std::isfinite(v)) throw key_error(file, &e, prefix + key, "not a finite number");
    out.push_back(v);
  }
  return out;
}

}  // namespace motopt::toml_util
