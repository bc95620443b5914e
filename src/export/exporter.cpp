// The registry of export formats, one line each.
#include "export/exporter.hpp"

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

}  // namespace motopt::exports
