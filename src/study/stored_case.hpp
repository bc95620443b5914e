#pragma once
// A case of a results database rebuilt from its stored resolved TOML: the case, its robot rooted at
// the support link, its MotionProblem and the stored optimum, ready to sample (motopt view).
#include <memory>
#include <string>
#include <vector>

#include "model/model.hpp"
#include "problem/case.hpp"
#include "problem/motion_problem.hpp"
#include "store/database.hpp"

namespace motopt::study {

struct RebuiltCase {
  std::string name;                                // "DB: case 4 (3fa2c19e0b7d)", for messages
  std::unique_ptr<problem::Case> c;                // held by pointer: problem refers to c and model
  std::unique_ptr<Model> model;
  std::unique_ptr<problem::MotionProblem> problem;
  std::vector<double> x;                           // the stored optimal variables
  double tf() const { return problem->tf(x.data()); }
};

/// Throws InputError naming the database and the case when it has no stored trajectory, or when
/// its robot files no longer match what it was solved with (joints, number of variables).
RebuiltCase rebuild_stored_case(const std::string& db_path, const store::StoredCase& sc);

}  // namespace motopt::study
