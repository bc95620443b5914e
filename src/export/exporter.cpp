// The registry of export formats, one line each.
#include "export/exporter.hpp"

#include <charconv>
#include <cmath>

#include "export/formats/formats.hpp"

namespace motopt::exports {

const std::vector<std::unique_ptr<Exporter>>& exporter_registry() {
  static const std::vector<std::unique_ptr<Exporter>> formats = [] {
    std::vector<std::unique_ptr<Exporter>> v;
    v.push_back(make_csv_exporter());
    v.push_back(make_links_exporter());
    v.push_back(make_seqplay_exporter());
    v.push_back(make_joint_trajectory_exporter());
    return v;
  }();
  return formats;
}

const Exporter* find_exporter(const std::string& name) {
  for (const auto& e : exporter_registry())
    if (name == e->name()) return e.get();
  return nullptr;
}

std::string number_text(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, x).ptr);
}

}  // namespace motopt::exports
