#pragma once
// Files and tables the CLI writes for a solved case.
#include <ostream>
#include <string>
#include <vector>

#include "problem/case.hpp"
#include "problem/motion_problem.hpp"
#include "solver/solve.hpp"

namespace motopt::cli {

void write_result_json(const std::string& path, const problem::Case& c, const Model& model, const solver::SolveResult& r);
/// One row per sample: t, q_*, qd_*, qdd_*, u_*, f_x f_y f_z m_x m_y m_z, cop_x cop_y.
void write_trajectory_csv(const std::string& path, const Model& model, const std::vector<problem::TrajectorySample>& s);
void print_result_summary(std::ostream& os, const problem::Case& c, const solver::SolveResult& r);

}  // namespace motopt::cli
