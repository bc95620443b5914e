// Every design kind, one line each.
#include "study/design.hpp"

#include <algorithm>

#include "study/designs/grid.hpp"
#include "study/designs/points.hpp"
#include "study/designs/sample.hpp"

namespace motopt::study {

const std::vector<DesignEntry>& design_registry() {
  static const std::vector<DesignEntry> kinds = {
      {"grid", "the Cartesian product of [grid.axes] and [[grid.zip]]", {"axes", "zip"}, &expand_grid},
      {"sample", "N points drawn by method = random | latin_hypercube | sobol", {"method", "samples", "seed", "axes"}, &expand_sample},
      {"points", "explicit points from a CSV file, one column per dotted path", {"points"}, &expand_points},
  };
  return kinds;
}

std::shared_ptr<toml::node> copy_value(const toml::node& n) {
  std::shared_ptr<toml::node> copy;
  n.visit([&](const auto& v) { copy = std::make_shared<std::decay_t<decltype(v)>>(v); });
  return copy;
}

std::vector<std::pair<std::string, const toml::node*>> entries_in_file_order(const toml::table& t) {
  std::vector<std::pair<std::string, const toml::node*>> ordered;
  for (const auto& [k, v] : t) ordered.emplace_back(std::string(k.str()), &v);
  std::stable_sort(ordered.begin(), ordered.end(), [](const auto& x, const auto& y) {
    const auto &px = x.second->source().begin, &py = y.second->source().begin;
    return px.line != py.line ? px.line < py.line : px.column < py.column;
  });
  return ordered;
}

}  // namespace motopt::study
