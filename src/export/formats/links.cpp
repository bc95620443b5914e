// --format links: every link origin's world position, and each link's URDF parent (src/export/README.md "links").
#include <map>
#include <nlohmann/json.hpp>

#include "dynamics/data.hpp"
#include "dynamics/rnea.hpp"
#include "export/formats/formats.hpp"

namespace motopt::exports {
namespace {

/// Each URDF link's parent link (null for the URDF root), for drawing the robot as a stick figure.
nlohmann::ordered_json urdf_parents(const Model& model) {
  std::map<std::string, nlohmann::ordered_json> sorted;
  for (const LinkFrame& l : model.links)
    sorted[l.name] = l.urdf_parent.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(l.urdf_parent);
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const auto& [k, v] : sorted) j[k] = v;
  return j;
}

/// One row per sample: t, then each link frame origin's world position (m), in model.links order.
void write_links_csv(std::ostream& out, const Model& model, const std::vector<problem::TrajectorySample>& s) {
  out << "t";
  for (const auto& l : model.links) out << "," << l.name << "_x," << l.name << "_y," << l.name << "_z";
  out << "\n";
  dynamics::Data data(model);
  for (const auto& r : s) {
    dynamics::forward_kinematics(model, data, r.q);
    out << number_text(r.t);
    for (int l = 0; l < static_cast<int>(model.links.size()); ++l) {
      const Vector3 p_WoLo_W = dynamics::link_pose(model, data, l).p;
      for (int i = 0; i < 3; ++i) out << "," << number_text(p_WoLo_W[i]);
    }
    out << "\n";
  }
}

class LinksExporter : public Exporter {
 public:
  const char* name() const override { return "links"; }
  const char* description() const override {
    return "FILE: t and every link origin's world position (<link>_x, _y, _z), and FILE.parents.json";
  }
  double default_rate() const override { return 100.0; }
  std::vector<std::string> files(const std::string& out) const override { return {out, out + ".parents.json"}; }
  bool allows_stdout() const override { return false; }
  void write(const ExportInput& in, const std::vector<std::ostream*>& out) const override {
    write_links_csv(*out.at(0), in.model, in.samples);
    *out.at(1) << urdf_parents(in.model).dump(1) << "\n";
  }
};

}  // namespace

std::unique_ptr<Exporter> make_links_exporter() { return std::make_unique<LinksExporter>(); }

}  // namespace motopt::exports
