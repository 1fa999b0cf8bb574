#include "robot/friction.h"

#include <cmath>

#include "core/error.h"

namespace pulsevs::robot {

std::string FrictionParams::Validate() const {
  if (!(coulomb >= 0.0) || !std::isfinite(coulomb)) return "coulomb must be finite and >= 0";
  if (!(breakaway >= coulomb) || !std::isfinite(breakaway)) {
    return "breakaway must be finite and >= coulomb";
  }
  if (!(viscous >= 0.0) || !std::isfinite(viscous)) return "viscous must be finite and >= 0";
  if (!(stribeck_velocity > 0.0) || !std::isfinite(stribeck_velocity)) {
    return "stribeck_velocity must be finite and > 0";
  }
  return "";
}

double FrictionParams::StribeckMagnitude(double v) const {
  const double r = v / stribeck_velocity;
  return coulomb + (breakaway - coulomb) * std::exp(-r * r);
}

FrictionSolution SolveFrictionStep(const Eigen::MatrixXd& M, double h, const Eigen::VectorXd& qd,
                                   const Eigen::VectorXd& b, const FrictionParams* params,
                                   double scale, const FrictionSolveOptions& options,
                                   Eigen::VectorXd* v, Eigen::VectorXd* tau_f,
                                   Eigen::Array<bool, Eigen::Dynamic, 1>* stuck) {
  const int n = static_cast<int>(b.size());
  PULSEVS_CHECK(M.rows() == n && M.cols() == n && qd.size() == n && h > 0.0);
  if (v->size() != n || !v->allFinite()) *v = b;
  stuck->setConstant(n, false);
  FrictionSolution sol;
  // Per-joint threshold μ_i and curvature M_ii/h + F_v,i.
  double mu[32], curvature[32];
  PULSEVS_CHECK(n <= 32);
  const double inv_h = 1.0 / h;
  for (int i = 0; i < n; ++i) {
    mu[i] = scale * params[i].StribeckMagnitude(qd[i]);
    curvature[i] = M(i, i) * inv_h + scale * params[i].viscous;
  }
  for (sol.sweeps = 1; sol.sweeps <= options.max_sweeps; ++sol.sweeps) {
    double change = 0.0;
    for (int i = 0; i < n; ++i) {
      // Gradient of the quadratic part at v_i = 0: r_i = Σ_{j≠i} H_ij (v_j − b_j) − H_ii b_i.
      double r = -M(i, i) * b[i];
      for (int j = 0; j < n; ++j) {
        if (j != i) r += M(i, j) * ((*v)[j] - b[j]);
      }
      r *= inv_h;
      const double excess = std::abs(r) - mu[i];
      const double vi = excess > 0.0 ? -std::copysign(excess, r) / curvature[i] : 0.0;
      change = std::max(change, std::abs(vi - (*v)[i]) / (1.0 + std::abs(vi)));
      (*v)[i] = vi;
    }
    if (change <= options.tolerance) {
      sol.converged = true;
      break;
    }
  }
  if (sol.sweeps > options.max_sweeps) sol.sweeps = options.max_sweeps;
  *tau_f = M * (*v - b) * inv_h;
  for (int i = 0; i < n; ++i) (*stuck)[i] = (*v)[i] == 0.0;
  return sol;
}

}  // namespace pulsevs::robot
