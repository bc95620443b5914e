#include "cli/output.hpp"

#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "model/errors.hpp"
#include "solver/result_json.hpp"

namespace motopt::cli {

void write_result_json(const std::string& path, const problem::Case& c, const Model& model, const solver::SolveResult& r) {
  nlohmann::ordered_json j;
  j["case_file"] = c.file;
  std::ostringstream toml_text;
  toml_text << c.resolved;
  j["case"] = toml_text.str();
  j["result"] = solver::result_to_json(r, model);
  std::ofstream out(path);
  if (!out) throw InputError(path + ": cannot write");
  out << j.dump(1) << "\n";
}

void write_trajectory_csv(const std::string& path, const Model& model, const std::vector<problem::TrajectorySample>& s) {
  std::ofstream out(path);
  if (!out) throw InputError(path + ": cannot write");
  out << "t";
  for (const char* prefix : {"q_", "qd_", "qdd_", "u_"})
    for (const auto& n : model.joint_names) out << "," << prefix << n;
  out << ",f_x,f_y,f_z,m_x,m_y,m_z,cop_x,cop_y\n";
  out << std::setprecision(10);
  for (const auto& r : s) {
    out << r.t;
    for (const Eigen::VectorXd* v : {&r.q, &r.qd, &r.qdd, &r.u})
      for (int k = 0; k < v->size(); ++k) out << "," << (*v)[k];
    out << "," << r.base_wrench[3] << "," << r.base_wrench[4] << "," << r.base_wrench[5] << "," << r.base_wrench[0]
        << "," << r.base_wrench[1] << "," << r.base_wrench[2] << "," << r.cop_x << "," << r.cop_y << "\n";
  }
}

void print_result_summary(std::ostream& os, const problem::Case& c, const solver::SolveResult& r) {
  char line[256];
  os << "case        " << c.file << "\n";
  std::snprintf(line, sizeof line, "status      %s (%d iterations)\n", r.status.c_str(), r.iterations);
  os << line;
  std::snprintf(line, sizeof line, "energy      %.4f J   objective %.6g   tf %.4f s\n", r.energy, r.objective, r.tf);
  os << line;
  std::snprintf(line, sizeof line, "size        %d variables, %d constraints, %d Jacobian nonzeros\n", r.n, r.m,
                r.nnz_jacobian);
  os << line;
  std::snprintf(line, sizeof line, "infeas.     primal %.2e   dual %.2e\n", r.primal_infeasibility, r.dual_infeasibility);
  os << line;
  std::snprintf(line, sizeof line, "time        %.3f s total = %.3f s Ipopt + %.3f s evaluations (%d)\n", r.time_total,
                r.time_ipopt, r.time_evaluations, r.evaluations);
  os << line;
  os << "violation   family         at instants   dense grid\n";
  for (int f = 0; f < static_cast<int>(problem::Family::kCount); ++f) {
    if (!r.violations.present[f]) continue;
    std::snprintf(line, sizeof line, "            %-14s %11.2e   %10.2e\n", problem::family_name(static_cast<problem::Family>(f)),
                  r.violations.at_instants[f], r.violations.dense[f]);
    os << line;
  }
}

}  // namespace motopt::cli
