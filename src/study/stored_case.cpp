#include "study/stored_case.hpp"

#include "model/errors.hpp"
#include "solver/solve.hpp"
#include "study/study.hpp"

namespace motopt::study {

RebuiltCase rebuild_stored_case(const std::string& db_path, const store::StoredCase& sc) {
  RebuiltCase r;
  r.name = db_path + ": case " + std::to_string(sc.id) + " (" + sc.hash.substr(0, 12) + ")";
  if (!sc.trajectory) throw InputError(r.name + " is " + sc.status + ": it has no stored trajectory");
  r.c = std::make_unique<problem::Case>(parse_case_text(sc.case_toml, r.name));
  r.model = std::make_unique<Model>(solver::load_case_model(*r.c));
  if (r.model->joint_names != sc.trajectory->joints)
    throw InputError(r.name + ": the joints of " + r.c->urdf + " differ from those the case was solved with");
  r.problem = std::make_unique<problem::MotionProblem>(*r.c, *r.model);
  if (static_cast<int>(sc.trajectory->x.size()) != r.problem->num_variables())
    throw InputError(r.name + ": " + std::to_string(sc.trajectory->x.size()) + " stored variables, the case has " +
                     std::to_string(r.problem->num_variables()));
  r.x = sc.trajectory->x;
  return r;
}

}  // namespace motopt::study
