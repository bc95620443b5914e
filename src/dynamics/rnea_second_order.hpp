#pragma once
// Second-order RNEA in the world frame: ∂/∂q of rnea_vjp's gradient of yᵀu + zᵀW, in closed form.
//
// With Y_i = z + Σ_{j ≼ i} y_j S_j and P_j = Y_{λ(j)} (z at the root), yᵀu + zᵀW = Σ_i Y_i·f_i
// (+ friction, q̇ only), and rnea_vjp's outputs take the body-sum form
//   g_q[j]   = −σ_j·F_j + Ψ̇_j·β_j + Ψ̈_j·α_j,   g_q̇[j] = 2Ψ̇_j·α_j + S_j·β_j,   g_q̈[j] = S_j·α_j,
// σ_j = S_j × P_j, α_j = Σ_{i ⪰ j} I_i Y_i = Ic_j P_j + A_j, β_j = Σ_{i ⪰ j} B_iᵀ Y_i = Bc_jᵀ P_j + B_j
// (A_j, B_j of rnea_vjp). Under a change of q_e everything at or below e rotates about S_e, which
// leaves every pairing unchanged; what remains is δv = Ψ̇_e, δa = Ψ̇_e × v + Ψ̈_e, δY = −σ_e on the
// bodies i ⪰ e, hence δΨ̇_j = Ψ̇_e × S_j, δΨ̈_j = Ψ̈_e × S_j + 2Ψ̇_e × Ψ̇_j (j ⪰ e) beyond the rotation,
// and the full tangents of the subtree sums at e are
//   δF_e = G_e,  U_e = δα_e = S_e ×* α_e − Ic_e σ_e,
//   V_e = δβ_e = S_e ×* β_e + Ψ̇_e ×* α_e − D_e Ψ̇_e − Bc_eᵀ σ_e,
// D_e = N_e + N_eᵀ, N_e = Σ_{i ⪰ e} (Y_i ×*) I_i = (P_e ×*) Ic_e + Σ_{j ⪰ e} y_j (S_j ×*) Ic_j
// (from Σ_i (δB_i)ᵀ Y_i = w ×* α − D w for δv = w). For a ≼ b (zero for unrelated joints):
//   ∂²/∂q_a∂q_b = −σ_a·G_b + Ψ̇_a·V_b + Ψ̈_a·U_b                       (symmetric)
//   ∂g_q̇[b]/∂q_a = −σ_a·H_b + Ψ̇_a·W_b,   W_b = S_b ×* α_b − D_b S_b
//   ∂g_q̈[b]/∂q_a = −σ_a·K_b
//   a ≺ b: ∂g_q̇[a]/∂q_b = 2Ψ̇_a·U_b + S_a·V_b,   ∂g_q̈[a]/∂q_b = S_a·U_b
// (G, H, K of rnea_derivatives). O(nq) 6×6 work plus a few 6-vector dots per related pair.
#include <vector>

#include <Eigen/Core>

#include "dynamics/data.hpp"

namespace motopt::dynamics {

/// Workspace of rnea_vjp_q_jacobian, sized once for the model (nq entries each); what it holds
/// between calls means nothing.
struct SecondOrderWorkspace {
  explicit SecondOrderWorkspace(int nq);
  explicit SecondOrderWorkspace(const Model& model) : SecondOrderWorkspace(model.nq) {}
  std::vector<Vector6> P, sigma;      // P_j = Y_{λ(j)}, σ_j = S_j × P_j
  std::vector<Vector6> A, B;          // rnea_vjp's subtree sums Σ y_i Ic_i S_i, Σ y_i Bc_iᵀ S_i
  std::vector<Vector6> U, V, W;       // the tangents above
  std::vector<Matrix6> Q;             // Σ_{i ⪰ j} y_i (S_i ×*) Ic_i
};

/// ∂/∂q of rnea_vjp's three outputs at fixed weights y (per joint) and z (on the base wrench W):
/// `out` is 3nq × nq, row block 0 = ∂(out_q)/∂q, block 1 = ∂(out_qd)/∂q, block 2 = ∂(out_qdd)/∂q,
/// i.e. ∂²(yᵀu + zᵀW)/∂q∂(q, q̇, q̈), column e = the direction q_e, at the state of the last
/// rnea_derivatives (or rnea_derivatives_update, with or without matrices). Friction depends on
/// q̇ alone and contributes nothing. Writes every entry of `out`; block 0 is exactly symmetric.
/// Reads data (S, Ψ̇, Ψ̈, Ic, Bc, G, H, K, SI, SB), changes only `ws`.
void rnea_vjp_q_jacobian(const Model& model, const Data& data, const Eigen::Ref<const Eigen::VectorXd>& y,
                         const Vector6& z, SecondOrderWorkspace& ws, Eigen::Ref<Eigen::MatrixXd> out);

}  // namespace motopt::dynamics
