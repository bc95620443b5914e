#include "problem/instant.hpp"

#include "model/errors.hpp"
#include "problem/case.hpp"

namespace motopt::problem {

InstantState::InstantState(const Model& model)
    : q(Eigen::VectorXd::Zero(model.nq)), qd(Eigen::VectorXd::Zero(model.nq)), qdd(Eigen::VectorXd::Zero(model.nq)),
      data(model) {}

RowScratch::RowScratch(int nq)
    : J_link(Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, nq)),
      J_com(Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, nq)),
      J_a(Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, nq)),
      J_b(Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, nq)),
      a(Eigen::VectorXd::Zero(nq)),
      b(Eigen::VectorXd::Zero(nq)) {}

int joint_index(const ProblemContext& ctx, const std::string& name, const std::string& key) {
  try {
    return ctx.model.joint_index(name);
  } catch (const InputError& e) {
    throw InputError(ctx.c.file, 0, key, e.what());
  }
}

int link_index(const ProblemContext& ctx, const std::string& name, const std::string& key) {
  try {
    return ctx.model.link_index(name);
  } catch (const InputError& e) {
    throw InputError(ctx.c.file, 0, key, e.what());
  }
}

std::vector<int> joints_moving(const ProblemContext& ctx, int link) {
  const int body = ctx.model.links[link].body;
  return body < 0 ? std::vector<int>{} : ctx.model.support[body];
}

}  // namespace motopt::problem
