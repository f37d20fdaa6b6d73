// Singularity-robust pseudo-inverse by per-singular-value damping, eqs. (6)-(7).
// Exact inverse on directions with sigma >= eps, smoothly damped below it.
#pragma once

#include "cms/core/jacobi_svd.hpp"

namespace cms::core {

//! eq. (7): lambda_i^2 = 0 for sigma >= eps, (1 - (sigma/eps)^2) lambda_max^2 below.
constexpr double damping_sq(double sigma, double eps, double lambda_max) noexcept {
  if (sigma >= eps) return 0.0;
  const double r = sigma / eps;
  return (1.0 - r * r) * lambda_max * lambda_max;
}

//! eq. (6): J° = sum_i sigma_i / (sigma_i^2 + lambda_i^2) v_i u_i^T, from a
//! precomputed SVD of the M x N matrix J. A direction with sigma = lambda = 0
//! contributes nothing (its gain is defined as 0, not 0/0).
template <int M, int N>
Eigen::Matrix<double, N, M> damped_pinv(const Svd<M, N>& s, double eps, double lambda_max) noexcept {
  Eigen::Matrix<double, M, 1> gain;
  for (int i = 0; i < M; ++i) {
    const double sg = s.sigma(i);
    const double den = sg * sg + damping_sq(sg, eps, lambda_max);
    gain(i) = den > 0.0 ? sg / den : 0.0;
  }
  return s.V * gain.asDiagonal() * s.U.transpose();
}

//! Convenience: SVD + eq. (6) in one call.
template <int M, int N>
Eigen::Matrix<double, N, M> damped_pinv(const Eigen::Matrix<double, M, N>& J, double eps,
                                        double lambda_max) noexcept {
  return damped_pinv(jacobi_svd(J), eps, lambda_max);
}

}  // namespace cms::core
