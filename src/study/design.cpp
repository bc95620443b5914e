// Every design kind, one line each.
#include "study/design.hpp"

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

}  // namespace motopt::study
