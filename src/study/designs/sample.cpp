#include "study/designs/sample.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <boost/random/mersenne_twister.hpp>
#include <boost/random/sobol.hpp>
#include <boost/random/uniform_01.hpp>
#include <boost/random/uniform_int_distribution.hpp>

#include "model/errors.hpp"
#include "model/toml_util.hpp"

namespace motopt::study {
namespace tu = toml_util;
namespace {

/// One sampled axis: how a unit coordinate u ∈ [0, 1) becomes a value.
struct SampledAxis {
  enum class Kind { kUniform, kLogUniform, kInteger, kChoice } kind = Kind::kUniform;
  double lo = 0, hi = 0;        // uniform, log_uniform (of the values, not their logs)
  int64_t ilo = 0, ihi = 0;     // integer, both included
  std::vector<std::shared_ptr<toml::node>> choices;

  std::shared_ptr<toml::node> value(double u) const {
    switch (kind) {
      case Kind::kUniform:
        return std::make_shared<toml::value<double>>(std::min(hi, lo + u * (hi - lo)));
      case Kind::kLogUniform:
        return std::make_shared<toml::value<double>>(
            std::clamp(std::exp(std::log(lo) + u * (std::log(hi) - std::log(lo))), lo, hi));
      case Kind::kInteger: {
        // ⌊u (hi − lo + 1)⌋ in long double: exact for spans up to 2^53.
        const long double span = static_cast<long double>(ihi) - static_cast<long double>(ilo) + 1.0L;
        const auto k = static_cast<int64_t>(std::floor(static_cast<long double>(u) * span));
        return std::make_shared<toml::value<int64_t>>(std::min(ihi, ilo + k));
      }
      case Kind::kChoice: {
        const auto k = static_cast<size_t>(std::floor(u * static_cast<double>(choices.size())));
        return choices[std::min(k, choices.size() - 1)];
      }
    }
    return nullptr;
  }
};

SampledAxis read_axis(const std::string& file, const toml::node& spec, const std::string& key) {
  const std::string where = tu::where(file, &spec, key);
  SampledAxis a;
  if (const toml::array* arr = spec.as_array()) {
    if (arr->empty()) throw InputError(where + ": empty list of choices");
    for (const auto& e : *arr) {
      if (e.is_table() || e.is_array_of_tables()) throw InputError(where + ": choices must be plain values");
      a.choices.push_back(copy_value(e));
    }
    a.kind = SampledAxis::Kind::kChoice;
    return a;
  }
  const toml::table* t = spec.as_table();
  if (!t || t->size() != 1)
    throw InputError(where + ": a sampled axis is {uniform = [lo, hi]}, {log_uniform = [lo, hi]}, "
                             "{integer = [lo, hi]} or a list of choices");
  const std::string kind(t->cbegin()->first.str());
  if (kind == "range" || kind == "linspace" || kind == "logspace")
    throw InputError(where + ": '" + kind + "' lists grid values; a sample draws from {uniform|log_uniform|integer = [lo, hi]}");
  if (kind != "uniform" && kind != "log_uniform" && kind != "integer")
    throw InputError(where + ": unknown sampled range '" + kind + "' (expected uniform, log_uniform or integer)");
  const std::string k = key + "." + kind;
  const toml::node* n = t->get(kind);
  const toml::array* lh = n->as_array();
  if (!lh || lh->size() != 2) throw tu::key_error(file, n, k, "expected [lo, hi]");
  if (kind == "integer") {
    const auto lo = (*lh)[0].value_exact<int64_t>(), hi = (*lh)[1].value_exact<int64_t>();
    if (!lo || !hi) throw tu::key_error(file, n, k, "expected two integers [lo, hi]");
    if (!(*lo < *hi)) throw tu::key_error(file, n, k, "lo = " + std::to_string(*lo) + " must be below hi = " + std::to_string(*hi));
    constexpr int64_t kMax = int64_t{1} << 53;  // exact in a double
    if (std::max(std::abs(*lo), std::abs(*hi)) > kMax) throw tu::key_error(file, n, k, "beyond ±2^53");
    a.kind = SampledAxis::Kind::kInteger, a.ilo = *lo, a.ihi = *hi;
    return a;
  }
  const auto v = tu::get_number_list(file, *t, key + ".", kind);  // finite numbers
  if (v.size() != 2) throw tu::key_error(file, n, k, "expected [lo, hi]");
  if (!(v[0] < v[1]))
    throw tu::key_error(file, n, k, "lo = " + tu::number_text(v[0]) + " must be below hi = " + tu::number_text(v[1]));
  if (kind == "log_uniform") {
    if (!(v[0] > 0) || !std::isnormal(v[0]))
      throw tu::key_error(file, n, k, "the log of lo = " + tu::number_text(v[0]) + ": a log-uniform range needs 0 < lo");
    a.kind = SampledAxis::Kind::kLogUniform;
  } else {
    if (!std::isfinite(v[1] - v[0])) throw tu::key_error(file, n, k, "hi − lo overflows a double");
    a.kind = SampledAxis::Kind::kUniform;
  }
  a.lo = v[0], a.hi = v[1];
  return a;
}

}  // namespace

std::vector<std::vector<double>> unit_sample(const std::string& method, int n, int d, unsigned long long seed) {
  std::vector<std::vector<double>> u(static_cast<size_t>(n), std::vector<double>(static_cast<size_t>(d)));
  if (method == "sobol") {
    // Boost's engine gives the coordinates of one point after another, each an integer in
    // [0, 2^64): the point's binary fraction.
    boost::random::sobol sobol(static_cast<std::size_t>(d));
    for (auto& p : u)
      for (auto& x : p) x = std::ldexp(static_cast<double>(sobol()), -64);
    return u;
  }
  boost::random::mt19937_64 rng(seed);
  boost::random::uniform_01<double> uniform;
  if (method == "random") {
    for (auto& p : u)
      for (auto& x : p) x = uniform(rng);
  } else {  // latin_hypercube: per axis, stratum π(i) of N for point i, uniform inside it
    std::vector<int> stratum(static_cast<size_t>(n));
    for (int k = 0; k < d; ++k) {
      std::iota(stratum.begin(), stratum.end(), 0);
      for (int i = n - 1; i > 0; --i) {  // Fisher–Yates
        boost::random::uniform_int_distribution<int> pick(0, i);
        std::swap(stratum[static_cast<size_t>(i)], stratum[static_cast<size_t>(pick(rng))]);
      }
      for (int i = 0; i < n; ++i)
        u[static_cast<size_t>(i)][static_cast<size_t>(k)] = (stratum[static_cast<size_t>(i)] + uniform(rng)) / n;
    }
  }
  return u;
}

DesignPoints expand_sample(const DesignInput& in) {
  const std::string& file = in.file;
  const toml::table& g = *in.grid;
  const std::string& gp = in.prefix;
  const std::string method = tu::get_string(file, g, gp, "method");
  if (method != "random" && method != "latin_hypercube" && method != "sobol")
    throw tu::key_error(file, g.get("method"), gp + "method",
                        "'" + method + "': expected \"random\", \"latin_hypercube\" or \"sobol\"");
  const toml::node* sn = g.get("samples");
  if (!sn) throw tu::key_error(file, &g, gp + "samples", "missing (the number of points to draw, ≥ 1)");
  const auto samples = sn->value_exact<int64_t>();
  if (!samples) throw tu::key_error(file, sn, gp + "samples", "expected an integer ≥ 1");
  if (*samples < 1) throw tu::key_error(file, sn, gp + "samples", std::to_string(*samples) + ": at least 1 point");
  if (*samples > in.limit)
    throw tu::key_error(file, sn, gp + "samples", std::to_string(*samples) + " makes the study exceed max_cases = " +
                        std::to_string(in.max_cases) + " (raise max_cases if this is intended)");
  unsigned long long seed = 0;
  if (const toml::node* s = g.get("seed")) {
    if (method == "sobol")
      throw tu::key_error(file, s, gp + "seed", "the Sobol sequence is deterministic (unscrambled): a seed does not apply");
    const auto v = s->value_exact<int64_t>();
    if (!v || *v < 0) throw tu::key_error(file, s, gp + "seed", "expected an integer ≥ 0");
    seed = static_cast<unsigned long long>(*v);
  }
  const toml::node* an = g.get("axes");
  if (!an) throw tu::key_error(file, &g, gp + "axes", "missing: the sampled fields, e.g. \"friction.cr\" = { uniform = [10.0, 100.0] }");
  const toml::table* at = an->as_table();
  if (!at || at->empty()) throw tu::key_error(file, an, gp + "axes", "expected a table of at least one sampled axis");
  // In the order of the file: coordinate k of the unit cube is the k-th axis written.
  const auto ordered = entries_in_file_order(*at);
  DesignPoints out;
  std::vector<SampledAxis> axes;
  for (const auto& [key, v] : ordered) {
    axes.push_back(read_axis(file, *v, gp + "axes." + key));
    out.fields.push_back(key);
  }
  const int n = static_cast<int>(*samples), d = static_cast<int>(axes.size());
  if (method == "sobol" && d > static_cast<int>(boost::random::default_sobol_table::max_dimension))
    throw tu::key_error(file, an, gp + "axes", std::to_string(d) + " axes: the Sobol table has " +
                        std::to_string(boost::random::default_sobol_table::max_dimension));
  out.position = unit_sample(method, n, d, seed);
  for (const auto& u : out.position) {
    std::vector<std::shared_ptr<toml::node>> values;
    for (int k = 0; k < d; ++k) values.push_back(axes[static_cast<size_t>(k)].value(u[static_cast<size_t>(k)]));
    out.values.push_back(std::move(values));
  }
  return out;
}

}  // namespace motopt::study
