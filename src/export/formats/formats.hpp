#pragma once
// The formats of exporter_registry(), one factory per file of formats/.
#include <memory>
#include <ostream>
#include <vector>

#include "export/exporter.hpp"
#include "model/toml_util.hpp"

namespace motopt::exports {

/// Every number of every format: the shortest text that reads back as exactly the same double.
using toml_util::number_text;

std::unique_ptr<Exporter> make_csv_exporter();               // formats/csv.cpp
std::unique_ptr<Exporter> make_links_exporter();             // formats/links.cpp
std::unique_ptr<Exporter> make_seqplay_exporter();           // formats/seqplay.cpp
std::unique_ptr<Exporter> make_joint_trajectory_exporter();  // formats/joint_trajectory.cpp

/// The trajectory CSV (formats/csv.cpp; also `motopt solve`'s trajectory.csv): one row per sample,
/// t, q_*, qd_*, qdd_*, u_* (joints in the URDF file's order), the base wrench f_x f_y f_z m_x m_y
/// m_z, cop_x cop_y (empty where f_z = 0), power (empty without actuator data); units in the
/// header, e.g. "q_J [rad]"; numbers as number_text.
void write_trajectory_csv(std::ostream& out, const Model& model, const std::vector<problem::TrajectorySample>& s);

}  // namespace motopt::exports
