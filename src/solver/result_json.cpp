#include "solver/result_json.hpp"

#include <cmath>

namespace motopt::solver {
namespace {

// JSON has no NaN/inf: non-finite numbers are written as null.
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
double num_from(const nlohmann::json& j) { return j.is_null() ? std::nan("") : j.get<double>(); }
}  // namespace

nlohmann::ordered_json result_to_json(const SolveResult& r, const Model& model, bool with_multipliers) {
  nlohmann::ordered_json j;
  j["status"] = r.status;
  j["status_code"] = r.status_code;
  j["optimal"] = r.optimal;
  j["iterations"] = r.iterations;
  j["objective"] = num(r.objective);
  j["energy"] = num(r.energy);
  j["tf"] = num(r.tf);
  j["primal_infeasibility"] = num(r.primal_infeasibility);
  j["dual_infeasibility"] = num(r.dual_infeasibility);
  j["size"] = {{"variables", r.n}, {"constraints", r.m}, {"jacobian_nonzeros", r.nnz_jacobian}};
  nlohmann::ordered_json vi, vd;
  double worst_i = 0, worst_d = 0;
  for (const problem::FamilyViolation& v : r.violations) {
    vi[v.family] = v.at_instants;
    vd[v.family] = v.dense;
    worst_i = std::max(worst_i, v.at_instants);
    worst_d = std::max(worst_d, v.dense);
  }
  j["violation"] = {{"at_instants", worst_i}, {"dense", worst_d}, {"at_instants_by_family", vi}, {"dense_by_family", vd}};
  j["time"] = {{"total", r.time_total}, {"ipopt", r.time_ipopt}, {"evaluations", r.time_evaluations},
               {"hessian", r.time_hessian}, {"hessian_calls", r.hessian_evaluations},
               {"evaluation_calls", r.evaluations}};
  j["joints"] = model.joint_names;
  j["x"] = r.x;
  if (with_multipliers) j["multipliers"] = {{"z_L", r.z_L}, {"z_U", r.z_U}, {"lambda", r.lambda}};
  nlohmann::ordered_json log = nlohmann::ordered_json::array();
  for (const auto& it : r.log)
    log.push_back({it.iter, it.restoration, num(it.objective), num(it.inf_pr), num(it.inf_du), num(it.mu),
                   num(it.alpha_pr), it.wall});
  j["log_columns"] = {"iter", "restoration", "objective", "inf_pr", "inf_du", "mu", "alpha_pr", "wall"};
  j["log"] = log;
  nlohmann::ordered_json sens = nlohmann::ordered_json::array();
  for (const Sensitivity& x : r.sensitivities)
    sens.push_back({{"field", x.field}, {"value", num(x.value)}, {"method", x.method}, {"regular", x.regular},
                    {"note", x.note}});
  j["sensitivities"] = sens;
  return j;
}

SolveResult result_from_json(const nlohmann::json& j) {
  try {
    SolveResult r;
    r.status = j.at("status").get<std::string>();
    r.status_code = j.at("status_code").get<int>();
    r.optimal = j.at("optimal").get<bool>();
    r.iterations = j.at("iterations").get<int>();
    r.objective = num_from(j.at("objective"));
    r.energy = num_from(j.at("energy"));
    r.tf = num_from(j.at("tf"));
    r.primal_infeasibility = num_from(j.at("primal_infeasibility"));
    r.dual_infeasibility = num_from(j.at("dual_infeasibility"));
    r.n = j.at("size").at("variables").get<int>();
    r.m = j.at("size").at("constraints").get<int>();
    r.nnz_jacobian = j.at("size").at("jacobian_nonzeros").get<int>();
    for (const problem::ConstraintEntry& e : problem::constraint_registry()) {  // in registry order
      const auto& vi = j.at("violation").at("at_instants_by_family");
      const auto& vd = j.at("violation").at("dense_by_family");
      if (vi.contains(e.name)) r.violations.push_back({e.name, vi.at(e.name).get<double>(), vd.at(e.name).get<double>()});
    }
    r.time_total = j.at("time").at("total").get<double>();
    r.time_ipopt = j.at("time").at("ipopt").get<double>();
    r.time_evaluations = j.at("time").at("evaluations").get<double>();
    r.time_hessian = j.at("time").value("hessian", 0.0);  // absent in results of earlier versions
    r.hessian_evaluations = j.at("time").value("hessian_calls", 0);
    r.evaluations = j.at("time").at("evaluation_calls").get<int>();
    r.x = j.at("x").get<std::vector<double>>();
    if (j.contains("multipliers")) {
      r.z_L = j["multipliers"].at("z_L").get<std::vector<double>>();
      r.z_U = j["multipliers"].at("z_U").get<std::vector<double>>();
      r.lambda = j["multipliers"].at("lambda").get<std::vector<double>>();
    }
    for (const auto& e : j.at("log")) {
      IterationLog it;
      it.iter = e.at(0).get<int>();
      it.restoration = e.at(1).get<bool>();
      it.objective = num_from(e.at(2));
      it.inf_pr = num_from(e.at(3));
      it.inf_du = num_from(e.at(4));
      it.mu = num_from(e.at(5));
      it.alpha_pr = num_from(e.at(6));
      it.wall = e.at(7).get<double>();
      r.log.push_back(it);
    }
    if (j.contains("sensitivities"))  // absent in results of earlier versions
      for (const auto& e : j.at("sensitivities"))
        r.sensitivities.push_back({e.at("field").get<std::string>(), num_from(e.at("value")),
                                   e.at("method").get<std::string>(), e.at("regular").get<bool>(),
                                   e.at("note").get<std::string>()});
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("malformed result document: ") + e.what());
  }
}

}  // namespace motopt::solver
