// Hand-rolled one-sided (Hestenes) Jacobi SVD of small fixed-size matrices.
// Constant work per call: a fixed sweep count, no convergence-dependent exit.
#pragma once

#include "cms/core/types.hpp"

#include <cmath>
#include <limits>

namespace cms::core {

enum class SvdStatus : std::uint8_t {
  Ok = 0,
  NonFinite = 1,  //!< input held NaN/Inf: result is sigma = 0, U = I, V = I[:, :M]
};

//! Sweep count for M columns of the transposed problem.
//! How the sweep count was chosen: cyclic Jacobi converges quadratically once the
//! off-diagonal mass is small (Henrici 1958; Demmel & Veselic 1992), so the sweeps
//! needed to reach the rotation threshold grow only slowly with M and hardly with
//! the data. test_jacobi_svd.cpp runs 55356 seeded matrices per size (166068 in
//! all: Gaussian, integer, masked, rank-deficient, sigma spread to 1e-12,
//! clustered sigma, 1e-300 and 1e+300 scale, single entries, graded rows, and the
//! robot's J, J_A and coupling matrices at random, elbow-stretched, wrist-singular,
//! R -> 0 and pitch -> -90 deg configurations, a quarter of those with locked
//! joints) and records the first clean sweep (no pair needed a rotation). Worst
//! seen: 3 (M=2), 7 (M=4), 10 (M=6; 4 matrices, all with two clusters of three
//! equal singular values 1 and 1e-3; 36 needed 9). The count is that plus two
//! sweeps, each of which squares the remaining off-diagonal mass; the test fails
//! if the margin ever shrinks. M=3 and M=5 (unused) get the next size's count.
constexpr int jacobi_sweeps(int M) noexcept { return M <= 1 ? 1 : (M <= 2 ? 5 : (M <= 4 ? 9 : 12)); }

//! Rotation threshold: a pair is orthogonal when |w_p.w_q| <= tol*|w_p||w_q|.
inline constexpr double kJacobiTol = 4.0 * std::numeric_limits<double>::epsilon();

//! Deflation level: a column with |w| <= kJacobiDeflate*||A||_F is at the rounding
//! level of A and is not rotated. When A is exactly rank-deficient with its rows
//! confined to fewer than M coordinates (fewer free joints than rows, or identical
//! columns such as A2/A3 in J_A), the rounding residue of the annihilated column
//! stays in the span of the others: no rotation can make it orthogonal, it only
//! shrinks by ~eps per sweep, so without this the SVD never converges and V gets
//! two parallel columns. 8 eps ||A||_F <= 8 sqrt(6) eps ||A||_2 < 1e-14 ||A||_2.
inline constexpr double kJacobiDeflate = 8.0 * std::numeric_limits<double>::epsilon();

//! Thin SVD of an M x N matrix with M <= N: A = U * diag(sigma) * V^T,
//! U is M x M orthogonal, V is N x M with orthonormal columns,
//! sigma sorted in non-increasing order.
template <int M, int N>
struct Svd {
  static_assert(M >= 1 && M <= N, "thin SVD for wide or square matrices");
  Eigen::Matrix<double, M, M> U;
  Eigen::Matrix<double, N, M> V;
  Eigen::Matrix<double, M, 1> sigma;
  SvdStatus status = SvdStatus::Ok;
  //! 1-based index of the first sweep in which no pair needed a rotation (0 = none
  //! seen within the fixed count, or the zero matrix, which runs no sweep).
  //! Diagnostic only: the loop never exits on it.
  int sweeps_to_converge = 0;
};

namespace detail {

//! Make column j of Q (N x M, columns < j not in `done` ignored) a unit vector
//! orthogonal to the columns flagged in `done`: modified Gram-Schmidt, twice,
//! over the canonical basis vector that leaves the largest residual.
template <int N, int M>
void complete_column(Eigen::Matrix<double, N, M>& Q, const std::array<bool, static_cast<std::size_t>(M)>& done,
                     int j) noexcept {
  double best_norm = -1.0;
  Eigen::Matrix<double, N, 1> best = Eigen::Matrix<double, N, 1>::Zero();
  for (int e = 0; e < N; ++e) {
    Eigen::Matrix<double, N, 1> x = Eigen::Matrix<double, N, 1>::Unit(e);
    for (int pass = 0; pass < 2; ++pass) {
      for (int k = 0; k < M; ++k) {
        if (done[static_cast<std::size_t>(k)]) x -= Q.col(k).dot(x) * Q.col(k);
      }
    }
    const double n = x.norm();
    if (n > best_norm) {
      best_norm = n;
      best = x;
    }
  }
  Q.col(j) = best / best_norm;
}

}  // namespace detail

//! One-sided Jacobi on B = A^T (N x M): rotate the M columns of W = B*V_B until
//! they are mutually orthogonal; then B = U_B Sigma V_B^T and A = V_B Sigma U_B^T.
//! Working on the M columns (not the N) means 1, 6 and 15 pairs per sweep for
//! the 2x6, 4x6 and 6x6 cases. Zero columns of A (locked joints masked out)
//! are zero rows of B and need no special case.
template <int M, int N>
Svd<M, N> jacobi_svd(const Eigen::Matrix<double, M, N>& A) noexcept {
  Svd<M, N> out;
  out.U.setIdentity();
  out.V.setZero();
  out.V.template topRows<M>().setIdentity();
  out.sigma.setZero();

  // Scale to max |a_ij| = 1 so that neither squares nor products over/underflow.
  double amax = 0.0;
  bool finite = true;
  for (int c = 0; c < N; ++c) {
    for (int r = 0; r < M; ++r) {
      const double a = A(r, c);
      finite = finite && std::isfinite(a);
      amax = std::fmax(amax, std::fabs(a));
    }
  }
  if (!finite) {
    out.status = SvdStatus::NonFinite;
    return out;
  }
  if (amax == 0.0) return out;  // zero matrix: sigma = 0 and any orthonormal U, V

  Eigen::Matrix<double, N, M> W = A.transpose() / amax;
  Eigen::Matrix<double, M, M> VB = Eigen::Matrix<double, M, M>::Identity();
  // Rotations preserve ||W||_F, so the deflation level is fixed for the whole run.
  // It also keeps zeta below 1/(8 eps)^2 (no overflow of zeta^2) and alpha*beta
  // above 1e-59 (no underflow), since ||W||_F >= 1 after the scaling.
  const double floor_sq = kJacobiDeflate * kJacobiDeflate * W.squaredNorm();

  constexpr int kSweeps = jacobi_sweeps(M);
  for (int sweep = 0; sweep < kSweeps; ++sweep) {
    bool rotated = false;
    for (int p = 0; p < M - 1; ++p) {
      for (int q = p + 1; q < M; ++q) {
        const double alpha = W.col(p).squaredNorm();
        const double beta = W.col(q).squaredNorm();
        const double gamma = W.col(p).dot(W.col(q));
        const bool needed =
            std::fmin(alpha, beta) > floor_sq && std::fabs(gamma) > kJacobiTol * std::sqrt(alpha * beta);
        // Rutishauser's stable rotation; the identity is applied when not needed
        // so every sweep does the same work whatever the data.
        double c = 1.0;
        double s = 0.0;
        if (needed) {
          const double zeta = (beta - alpha) / (2.0 * gamma);
          const double t = std::copysign(1.0, zeta) / (std::fabs(zeta) + std::sqrt(1.0 + zeta * zeta));
          c = 1.0 / std::sqrt(1.0 + t * t);
          s = c * t;
        }
        rotated = rotated || needed;
        for (int r = 0; r < N; ++r) {
          const double wp = W(r, p);
          const double wq = W(r, q);
          W(r, p) = c * wp - s * wq;
          W(r, q) = s * wp + c * wq;
        }
        for (int r = 0; r < M; ++r) {
          const double vp = VB(r, p);
          const double vq = VB(r, q);
          VB(r, p) = c * vp - s * vq;
          VB(r, q) = s * vp + c * vq;
        }
      }
    }
    if (!rotated && out.sweeps_to_converge == 0) out.sweeps_to_converge = sweep + 1;  // 1-based
  }

  // Column norms are the singular values; sort them (and the columns) descending.
  constexpr auto kM = static_cast<std::size_t>(M);
  std::array<double, kM> norms{};
  std::array<int, kM> order{};
  for (int j = 0; j < M; ++j) {
    norms[static_cast<std::size_t>(j)] = W.col(j).norm();
    order[static_cast<std::size_t>(j)] = j;
  }
  for (int i = 1; i < M; ++i) {  // insertion sort, M <= 6
    const int key = order[static_cast<std::size_t>(i)];
    int j = i - 1;
    while (j >= 0 && norms[static_cast<std::size_t>(order[static_cast<std::size_t>(j)])] <
                         norms[static_cast<std::size_t>(key)]) {
      order[static_cast<std::size_t>(j + 1)] = order[static_cast<std::size_t>(j)];
      --j;
    }
    order[static_cast<std::size_t>(j + 1)] = key;
  }

  // Below this relative size a column is rounding noise with no reliable
  // direction (or exactly zero): its singular vector is completed instead.
  // A deflated column (never rotated) is used only if it happens to be orthogonal
  // to the columns already taken; otherwise its direction is completed too and
  // its norm, at the rounding level of A, is kept in sigma (keeps sigma sorted).
  const double sigma_max = norms[static_cast<std::size_t>(order[0])];
  const double noise = sigma_max * 1e-150;
  std::array<bool, kM> done{};
  for (int j = 0; j < M; ++j) {
    const int src = order[static_cast<std::size_t>(j)];
    const double n = norms[static_cast<std::size_t>(src)];
    out.sigma(j) = n * amax;
    out.U.col(j) = VB.col(src);
    if (n > noise) {
      const Eigen::Matrix<double, N, 1> v = W.col(src) / n;
      bool usable = true;
      if (n * n <= floor_sq) {
        for (int k = 0; k < j; ++k) {
          usable = usable && !(done[static_cast<std::size_t>(k)] &&
                               std::fabs(out.V.col(k).dot(v)) > 4.0 * kJacobiTol);
        }
      }
      if (usable) {
        out.V.col(j) = v;
        done[static_cast<std::size_t>(j)] = true;
      }
    } else {
      out.sigma(j) = 0.0;
    }
  }
  for (int j = 0; j < M; ++j) {
    if (!done[static_cast<std::size_t>(j)]) {
      detail::complete_column<N, M>(out.V, done, j);
      done[static_cast<std::size_t>(j)] = true;
    }
  }
  return out;
}

//! Smallest singular value (sigma is sorted).
template <int M, int N>
double min_singular_value(const Svd<M, N>& s) noexcept {
  return s.sigma(M - 1);
}

}  // namespace cms::core
