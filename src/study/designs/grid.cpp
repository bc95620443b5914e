#include "study/designs/grid.hpp"

#include <algorithm>
#include <cmath>

#include "model/errors.hpp"
#include "model/toml_util.hpp"

namespace motopt::study {
namespace tu = toml_util;
namespace {

constexpr double kMaxIntegerAxisValue = 9007199254740992.0;  // 2^53: integers exact in a double

struct Axis {
  std::vector<std::string> keys;                                 // 1 key, or several for a zip
  std::vector<std::vector<std::shared_ptr<toml::node>>> values;  // values[key][i]
  std::vector<double> position;                                  // each value's place on [0, 1]
  size_t size() const { return values.front().size(); }
};

/// Values of one axis: a list, or {range = [start, stop, step]}, {linspace = [a, b, n]},
/// {logspace = [a, b, n]} (10^a … 10^b). The count is checked against `limit` in double before
/// anything is allocated, and every value generated must be a finite double. `log_scale` tells
/// whether the axis is spaced in log10.
std::vector<std::shared_ptr<toml::node>> axis_values(const std::string& file, const toml::node& spec,
                                                     const std::string& key, int limit, bool& log_scale) {
  std::vector<std::shared_ptr<toml::node>> out;
  log_scale = false;
  auto where = tu::where(file, &spec, key);
  const auto too_many = [&](double count) {
    if (!(count <= limit))  // also NaN
      throw InputError(where + ": " + tu::number_text(count) + " values exceed max_cases = " + std::to_string(limit));
  };
  if (const toml::array* a = spec.as_array()) {
    too_many(static_cast<double>(a->size()));
    for (const auto& e : *a) {
      if (e.is_table() || e.is_array_of_tables()) throw InputError(where + ": axis values must be plain values");
      out.push_back(copy_value(e));
    }
  } else if (const toml::table* t = spec.as_table()) {
    if (t->size() != 1) throw InputError(where + ": expected a list or one of {range, linspace, logspace}");
    const std::string kind(t->cbegin()->first.str());
    const std::string p = key + ".";
    if (kind == "uniform" || kind == "log_uniform" || kind == "integer")
      throw InputError(where + ": '" + kind + "' is a sampled range: it needs kind = \"sample\" in this [[grid]]");
    if (kind != "range" && kind != "linspace" && kind != "logspace")
      throw InputError(where + ": unknown axis kind '" + kind + "' (expected range, linspace or logspace)");
    const auto v = tu::get_number_list(file, *t, p, kind);  // finite numbers
    if (kind == "range") {
      if (v.size() != 3 || v[2] == 0 || (v[1] - v[0]) / v[2] < 0)
        throw InputError(where + ": range = [start, stop, step] with a step of the direction of stop − start");
      const bool integers = std::all_of(v.begin(), v.end(), [](double x) { return x == std::floor(x); }) &&
                            t->get(kind)->as_array()->is_homogeneous(toml::node_type::integer);
      if (integers && (std::abs(v[0]) > kMaxIntegerAxisValue || std::abs(v[1]) > kMaxIntegerAxisValue))
        throw InputError(where + ": integer range beyond ±2^53 (not exact in a double)");
      const double span = (v[1] - v[0]) / v[2];  // ≥ 0; +inf when stop − start overflows
      too_many(std::floor(span + 1e-9) + 1.0);
      const auto count = static_cast<long long>(std::floor(span + 1e-9)) + 1;
      for (long long i = 0; i < count; ++i) {
        double x = v[0] + static_cast<double>(i) * v[2];
        if (std::abs(x - v[1]) <= 1e-9 * std::abs(v[2])) x = v[1];  // the stop as written, not start + i·step
        if (!std::isfinite(x)) throw InputError(where + ": value " + std::to_string(i) + " is not a finite number");
        if (integers) out.push_back(std::make_shared<toml::value<int64_t>>(static_cast<int64_t>(std::llround(x))));
        else out.push_back(std::make_shared<toml::value<double>>(x));
      }
    } else {
      if (v.size() != 3 || !(v[2] >= 1) || v[2] != std::floor(v[2]))
        throw InputError(where + ": " + kind + " = [start, stop, count] with an integer count ≥ 1");
      too_many(v[2]);
      log_scale = kind == "logspace";
      const auto count = static_cast<long long>(v[2]);
      for (long long i = 0; i < count; ++i) {
        const double f = count == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(count - 1);
        const double x = i == count - 1 && count > 1 ? v[1] : v[0] * (1.0 - f) + v[1] * f;  // both ends exact
        const double value = kind == "logspace" ? std::pow(10.0, x) : x;
        // 10^x must be a normal double: 10^400 is inf, 10^-400 is 0.
        if (!std::isfinite(value) || (kind == "logspace" && !std::isnormal(value)))
          throw InputError(where + ": value " + std::to_string(i) + " (" + (kind == "logspace" ? "10^" : "") +
                           tu::number_text(x) + ") is not a finite non-zero double");
        out.push_back(std::make_shared<toml::value<double>>(value));
      }
    }
  } else {
    throw InputError(where + ": an axis is a list of values or a table {range|linspace|logspace = [...]}");
  }
  if (out.empty()) throw InputError(where + ": empty axis");
  return out;
}

/// Each value's place on [0, 1]: (v − min)/(max − min) for an axis of one numeric field (of log10 v
/// on a logspace), else its index / (n − 1): unevenly spaced values keep their distances.
std::vector<double> axis_positions(const Axis& a, bool log_scale) {
  const size_t n = a.size();
  std::vector<double> pos(n, 0.0), v(n);
  bool numeric = a.keys.size() == 1;
  for (size_t i = 0; numeric && i < n; ++i) {
    const auto x = a.values[0][i]->value<double>();  // integers too
    numeric = x.has_value() && std::isfinite(*x);
    if (numeric) v[i] = log_scale ? std::log10(*x) : *x;
  }
  const double lo = numeric ? *std::min_element(v.begin(), v.end()) : 0.0;
  const double hi = numeric ? *std::max_element(v.begin(), v.end()) : 0.0;
  for (size_t i = 0; i < n; ++i) {
    if (numeric) pos[i] = hi > lo ? (v[i] - lo) / (hi - lo) : 0.0;
    else pos[i] = n > 1 ? static_cast<double>(i) / static_cast<double>(n - 1) : 0.0;
  }
  return pos;
}

}  // namespace

DesignPoints expand_grid(const DesignInput& in) {
  const std::string& path = in.file;
  const toml::table& g = *in.grid;
  const std::string& gp = in.prefix;
  std::vector<Axis> axes;
  if (const toml::node* a = g.get("axes")) {
    const toml::table* at = a->as_table();
    if (!at) throw tu::key_error(path, a, gp + "axes", "expected a table of axes");
    // In the order of the file: the last axis varies fastest.
    const auto ordered = entries_in_file_order(*at);
    for (const auto& [key, v] : ordered) {
      Axis axis;
      bool log_scale = false;
      axis.keys = {key};
      axis.values = {axis_values(path, *v, gp + "axes." + key, in.max_cases, log_scale)};
      axis.position = axis_positions(axis, log_scale);
      axes.push_back(std::move(axis));
    }
  }
  if (const toml::node* z = g.get("zip")) {
    const toml::array* za = z->as_array();
    if (!za || !za->is_array_of_tables()) throw tu::key_error(path, z, gp + "zip", "expected [[grid.zip]] tables");
    for (size_t zi = 0; zi < za->size(); ++zi) {
      const toml::table& zt = *(*za)[zi].as_table();
      const std::string zp = gp + "zip[" + std::to_string(zi) + "]";
      Axis axis;
      for (const auto& [k, v] : zt) {
        const std::string key(k.str());
        bool log_scale = false;
        axis.keys.push_back(key);
        axis.values.push_back(axis_values(path, v, zp + "." + key, in.max_cases, log_scale));
        if (axis.values.back().size() != axis.values.front().size())
          throw tu::key_error(path, &v, zp + "." + key, "zipped fields must have equal lengths (" +
                              std::to_string(axis.values.back().size()) + " vs " +
                              std::to_string(axis.values.front().size()) + ")");
      }
      if (axis.keys.empty()) throw tu::key_error(path, &zt, zp, "empty zip");
      axis.position = axis_positions(axis, false);
      axes.push_back(std::move(axis));
    }
  }
  long long count = 1;
  for (const auto& a : axes) {
    count *= static_cast<long long>(a.size());
    if (count > in.limit)
      throw InputError(path + ": grid '" + in.name + "' makes the study exceed max_cases = " +
                       std::to_string(in.max_cases) + " (raise max_cases if this is intended)");
  }

  DesignPoints out;
  for (const auto& a : axes) out.fields.insert(out.fields.end(), a.keys.begin(), a.keys.end());
  // Cartesian product, last axis fastest.
  std::vector<size_t> pos(axes.size(), 0);
  for (long long c = 0; c < count; ++c) {
    long long rest = c;
    for (int a = static_cast<int>(axes.size()) - 1; a >= 0; --a) {
      pos[a] = static_cast<size_t>(rest % static_cast<long long>(axes[a].size()));
      rest /= static_cast<long long>(axes[a].size());
    }
    std::vector<std::shared_ptr<toml::node>> values;
    std::vector<double> position;
    for (size_t a = 0; a < axes.size(); ++a) {
      for (size_t k = 0; k < axes[a].keys.size(); ++k) values.push_back(axes[a].values[k][pos[a]]);
      position.push_back(axes[a].position[pos[a]]);
    }
    out.values.push_back(std::move(values));
    out.position.push_back(std::move(position));
  }
  return out;
}

}  // namespace motopt::study
