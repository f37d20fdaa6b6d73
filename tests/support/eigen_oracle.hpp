// Eigen's SVD as the oracle of the core's numerics, and seeded random M x 6 test matrices with
// prescribed singular values; the decompositions are compiled once, in eigen_oracle.cpp (M = 2, 4, 6).
#pragma once

#include "splitmix64.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <ostream>
#include <random>

namespace cms::test {

// Columns of every oracle matrix: the arm's six joints. Rows M: a task block (2: roll and
// pitch, 4: the secondary rows, 6: the whole J). Why compiled apart: Eigen's JacobiSVD and
// HouseholderQR for these sizes cost ~30 s of g++ per translation unit and build tree.
constexpr int kOracleCols = 6;
template <int M>
using OracleMat = Eigen::Matrix<double, M, kOracleCols>;

// The oracle tests' seeded generator. A failure report's seed regenerates its matrix.
struct GaussRng {
  explicit GaussRng(std::uint64_t seed) : eng(seed) {}
  double normal() { return gauss(eng); }
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(eng); }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(eng); }
  std::mt19937_64 eng;
  std::normal_distribution<double> gauss{0.0, 1.0};
};

// Seed of one case: neighbouring (family, M, index) give unrelated streams.
inline std::uint64_t case_seed(int family, int M, int index) noexcept {
  return SplitMix64((static_cast<std::uint64_t>(family) << 40U) ^ (static_cast<std::uint64_t>(M) << 32U) ^
                    static_cast<std::uint64_t>(index))
      .next();
}

template <int R, int C>
Eigen::Matrix<double, R, C> gaussian(GaussRng& rng) {
  Eigen::Matrix<double, R, C> X;
  for (int c = 0; c < C; ++c) {
    for (int r = 0; r < R; ++r) X(r, c) = rng.normal();
  }
  return X;
}

// Q factor of a Gaussian K x K matrix (K = 2, 4, 6): random orthogonal (Haar up to column signs,
// which do not matter here).
template <int K>
Eigen::Matrix<double, K, K> random_orthogonal(GaussRng& rng);

// A = Q1 diag(sigma) Q2^T with prescribed singular values (up to the rounding of the products).
template <int M>
OracleMat<M> with_singular_values(GaussRng& rng, const Eigen::Matrix<double, M, 1>& sigma);

// Eigen::JacobiSVD of A: singular values only, or with full U (M x M) and V (6 x 6).
template <int M>
Eigen::Matrix<double, M, 1> eigen_singular_values(const OracleMat<M>& A);
template <int M>
struct EigenSvd {
  Eigen::Matrix<double, M, 1> sigma;
  Eigen::Matrix<double, M, M> U;
  Eigen::Matrix<double, kOracleCols, kOracleCols> V;
};
template <int M>
EigenSvd<M> eigen_svd(const OracleMat<M>& A);

// The Moore-Penrose inverse of a full-row-rank A: A^T (A A^T)^-1, by Cholesky, an oracle that
// shares no step with an SVD. Its error grows with cond(A)^2: ~1e-14 relative for cond <= 15.
template <int M>
Eigen::Matrix<double, kOracleCols, M> moore_penrose(const OracleMat<M>& A);

// A matrix in a failure report, at full precision (17 digits round-trip a double).
template <int M>
struct Printed {
  const OracleMat<M>& A;
};
template <int M>
std::ostream& operator<<(std::ostream& os, const Printed<M>& p) {
  const auto old_precision = os.precision(17);
  for (int r = 0; r < M; ++r) {
    os << (r == 0 ? "\n[[" : " [");
    for (int c = 0; c < kOracleCols; ++c) os << p.A(r, c) << (c + 1 < kOracleCols ? ", " : "]");
    os << (r + 1 < M ? ",\n" : "]");
  }
  os.precision(old_precision);
  return os;
}

#define CMS_EIGEN_ORACLE_SIZE(M)                                                                           \
  extern template Eigen::Matrix<double, M, M> random_orthogonal<M>(GaussRng&);                            \
  extern template OracleMat<M> with_singular_values<M>(GaussRng&, const Eigen::Matrix<double, M, 1>&);   \
  extern template Eigen::Matrix<double, M, 1> eigen_singular_values<M>(const OracleMat<M>&);               \
  extern template EigenSvd<M> eigen_svd<M>(const OracleMat<M>&);                                           \
  extern template Eigen::Matrix<double, kOracleCols, M> moore_penrose<M>(const OracleMat<M>&);
CMS_EIGEN_ORACLE_SIZE(2)
CMS_EIGEN_ORACLE_SIZE(4)
CMS_EIGEN_ORACLE_SIZE(6)
#undef CMS_EIGEN_ORACLE_SIZE

}  // namespace cms::test
