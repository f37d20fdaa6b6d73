// The one instantiation of Eigen's SVD and QR for the oracle tests (eigen_oracle.hpp), for the
// row counts M = 2, 4, 6 of the M x 6 task matrices.
#include "eigen_oracle.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <Eigen/SVD>

namespace cms::test {

template <int K>
Eigen::Matrix<double, K, K> random_orthogonal(GaussRng& rng) {
  const Eigen::HouseholderQR<Eigen::Matrix<double, K, K>> qr(gaussian<K, K>(rng));
  return qr.householderQ();
}

template <int M>
OracleMat<M> with_singular_values(GaussRng& rng, const Eigen::Matrix<double, M, 1>& sigma) {
  const Eigen::Matrix<double, M, M> Q1 = random_orthogonal<M>(rng);
  const Eigen::Matrix<double, kOracleCols, M> Q2 = random_orthogonal<kOracleCols>(rng).template leftCols<M>();
  return Q1 * sigma.asDiagonal() * Q2.transpose();
}

template <int M>
Eigen::Matrix<double, M, 1> eigen_singular_values(const OracleMat<M>& A) {
  return Eigen::JacobiSVD<OracleMat<M>>(A).singularValues();
}

template <int M>
EigenSvd<M> eigen_svd(const OracleMat<M>& A) {
  const Eigen::JacobiSVD<OracleMat<M>> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return {svd.singularValues(), svd.matrixU(), svd.matrixV()};
}

template <int M>
Eigen::Matrix<double, kOracleCols, M> moore_penrose(const OracleMat<M>& A) {
  const Eigen::Matrix<double, M, M> G = A * A.transpose();
  return A.transpose() * G.llt().solve(Eigen::Matrix<double, M, M>::Identity());
}

#define CMS_EIGEN_ORACLE_SIZE(M)                                                                    \
  template Eigen::Matrix<double, M, M> random_orthogonal<M>(GaussRng&);                            \
  template OracleMat<M> with_singular_values<M>(GaussRng&, const Eigen::Matrix<double, M, 1>&);   \
  template Eigen::Matrix<double, M, 1> eigen_singular_values<M>(const OracleMat<M>&);               \
  template EigenSvd<M> eigen_svd<M>(const OracleMat<M>&);                                         \
  template Eigen::Matrix<double, kOracleCols, M> moore_penrose<M>(const OracleMat<M>&);
CMS_EIGEN_ORACLE_SIZE(2)
CMS_EIGEN_ORACLE_SIZE(4)
CMS_EIGEN_ORACLE_SIZE(6)
#undef CMS_EIGEN_ORACLE_SIZE

}  // namespace cms::test
