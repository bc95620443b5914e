#pragma once
// Strict reading of TOML tables with toml++: every error names the file, the line and the dotted
// key. Shared by the actuator sidecar (model), case files (problem) and study files (study).
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "model/errors.hpp"

namespace motopt::toml_util {

/// "FILE:LINE: key 'a.b': " prefix for an error about a node.
inline std::string where(const std::string& file, const toml::node* node, const std::string& key) {
  std::string s = file;
  if (node && node->source().begin.line > 0) s += ":" + std::to_string(node->source().begin.line);
  s += ": key '" + key + "'";
  return s;
}

/// A toml++ syntax error in `path` as InputError "PATH:LINE:COL: TOML syntax error: message".
inline InputError syntax_error(const std::string& path, const toml::parse_error& e) {
  const auto& b = e.source().begin;
  return InputError(path + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) +
                    ": TOML syntax error: " + std::string(e.description()));
}

/// Parses a TOML file; a syntax error becomes InputError "FILE:LINE:COL: message".
inline toml::table parse_file(const std::string& path) {
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    if (std::string(e.description()).find("could not be opened") != std::string::npos)
      throw InputError(path + ": cannot open file");
    throw syntax_error(path, e);
  }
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

/// Rejects keys of `table` not in `allowed`.
inline void check_keys(const std::string& file, const toml::table& table, const std::string& prefix,
                       const std::set<std::string>& allowed) {
  for (const auto& [k, v] : table) {
    const std::string key(k.str());
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw InputError(where(file, &v, prefix + key) + ": unknown key (expected one of: " + list + ")");
    }
  }
}

/// A finite number (integers accepted). Throws naming the key when absent, of another type or
/// not finite.
inline double get_number(const std::string& file, const toml::table& t, const std::string& prefix,
                         const std::string& key) {
  const toml::node* n = t.get(key);
  if (!n) throw InputError(where(file, &t, prefix + key) + ": missing");
  double v;
  if (auto d = n->as_floating_point()) v = d->get();
  else if (auto i = n->as_integer()) v = static_cast<double>(i->get());
  else throw InputError(where(file, n, prefix + key) + ": expected a number");
  if (!std::isfinite(v)) throw InputError(where(file, n, prefix + key) + ": not a finite number");
  return v;
}

inline double get_number_or(const std::string& file, const toml::table& t, const std::string& prefix,
                            const std::string& key, double fallback) {
  return t.contains(key) ? get_number(file, t, prefix, key) : fallback;
}

inline long long get_integer(const std::string& file, const toml::table& t, const std::string& prefix,
                             const std::string& key) {
  const toml::node* n = t.get(key);
  if (!n) throw InputError(where(file, &t, prefix + key) + ": missing");
  if (auto i = n->as_integer()) return i->get();
  if (auto d = n->as_floating_point()) {
    const double x = d->get();
    if (std::isfinite(x) && x == std::floor(x) && std::fabs(x) < 1e15) return static_cast<long long>(x);
  }
  throw InputError(where(file, n, prefix + key) + ": expected an integer");
}

inline long long get_integer_or(const std::string& file, const toml::table& t, const std::string& prefix,
                                const std::string& key, long long fallback) {
  return t.contains(key) ? get_integer(file, t, prefix, key) : fallback;
}

inline std::string get_string(const std::string& file, const toml::table& t, const std::string& prefix,
                              const std::string& key) {
  const toml::node* n = t.get(key);
  if (!n) throw InputError(where(file, &t, prefix + key) + ": missing");
  if (auto s = n->as_string()) return s->get();
  throw InputError(where(file, n, prefix + key) + ": expected a string");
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
  throw InputError(where(file, n, prefix + key) + ": expected true or false");
}

inline const toml::table& get_table(const std::string& file, const toml::table& t, const std::string& prefix,
                                    const std::string& key) {
  const toml::node* n = t.get(key);
  if (!n) throw InputError(where(file, &t, prefix + key) + ": missing table");
  if (auto tt = n->as_table()) return *tt;
  throw InputError(where(file, n, prefix + key) + ": expected a table");
}

/// A list of finite numbers.
inline std::vector<double> get_number_list(const std::string& file, const toml::table& t,
                                           const std::string& prefix, const std::string& key) {
  const toml::node* n = t.get(key);
  if (!n) throw InputError(where(file, &t, prefix + key) + ": missing");
  const toml::array* a = n->as_array();
  if (!a) throw InputError(where(file, n, prefix + key) + ": expected a list of numbers");
  std::vector<double> out;
  for (const auto& e : *a) {
    double v;
    if (auto d = e.as_floating_point()) v = d->get();
    else if (auto i = e.as_integer()) v = static_cast<double>(i->get());
    else throw InputError(where(file, &e, prefix + key) + ": expected a list of numbers");
    if (!std::isfinite(v)) throw InputError(where(file, &e, prefix + key) + ": not a finite number");
    out.push_back(v);
  }
  return out;
}

}  // namespace motopt::toml_util
