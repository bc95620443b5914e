#pragma once
// A criterion: one file under src/problem/criteria/ holds its keys (CriterionSpec) and its value
// and derivatives (Criterion). The criterion is a sum of shares at instants plus a term in tf:
//   C(x) = Σ_i c_i(q_i, q̇_i, q̈_i, tf) + C_tf(tf)
// (an integral: c_i = tf · w_i · φ(u_i, q̇_i), w_i the trapezoid weights; a speed at an instant:
// one share; the duration: C_tf = tf). It registers in one line of src/problem/registry.cpp.
#include <memory>
#include <string>
#include <vector>

#include "problem/instant.hpp"

namespace motopt::problem {

class CaseReader;

/// An instant as a criterion sees it.
struct InstantInfo {
  int index;           // into the problem's instants
  double quad_weight;  // trapezoid weight of the integration points at it (0 elsewhere), × tf = its dt
};

class Criterion {
 public:
  virtual ~Criterion() = default;
  virtual Curvature curvature() const = 0;
  /// Whether instant i has a share.
  virtual bool has_share(const InstantInfo& i) const = 0;
  /// C(x) from the states at every instant (quad_weight[i] per instant).
  virtual double value(const std::vector<InstantState>& instants, const std::vector<double>& quad_weight,
                       double tf) const = 0;
  /// out (3 nq: ∂/∂q, ∂/∂q̇, ∂/∂q̈) += scale · ∂c_i/∂(q, q̇, q̈).
  virtual void add_share_gradient(const InstantInfo& i, const InstantState& st, double tf, double scale,
                                  RowScratch& s, double* out) const = 0;
  /// scale · ∂c_i/∂tf at a fixed state.
  virtual double share_tf_partial(const InstantInfo& i, const InstantState& st, double tf, double scale) const = 0;
  /// Whether each share is tf times a function of the state (an integral's dt = tf·w_i), so that
  /// ∂²c_i/∂s∂tf = (∂c_i/∂s)/tf and ∂²c_i/∂tf² = 0 at a fixed state; otherwise a share does not
  /// depend on tf at a fixed state (share_tf_partial 0). The Hessian's tf column relies on it.
  virtual bool shares_linear_in_tf() const { return false; }
  /// kDynamics: scale times c_i's y, z and curvatures, added into w.
  virtual void add_dynamics_weights(const InstantInfo& /*i*/, const InstantState& /*st*/, double /*tf*/, double /*scale*/,
                                    DynamicsWeights& /*w*/) const {}
  /// C_tf and its first two derivatives.
  virtual double tf_term(double /*tf*/) const { return 0.0; }
  virtual double tf_term_derivative(double /*tf*/) const { return 0.0; }
  virtual double tf_term_curvature(double /*tf*/) const { return 0.0; }
};

class CriterionSpec {
 public:
  virtual ~CriterionSpec() = default;
  /// The criterion on a robot; InputError naming the key for an unknown link or missing data.
  virtual std::unique_ptr<Criterion> bind(const ProblemContext& ctx, const InstantOf& instant_of) const = 0;
  /// Instants it needs, known before binding (the instant list is built from them).
  virtual void point_instants(std::vector<double>& /*s*/) const {}
};

/// A registered criterion: criterion.type = name. `read` declares its keys under [criterion].
struct CriterionEntry {
  const char* name;
  const char* doc;
  std::shared_ptr<const CriterionSpec> (*read)(CaseReader& criterion);
};

const std::vector<CriterionEntry>& criterion_registry();

}  // namespace motopt::problem
