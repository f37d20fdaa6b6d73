// eq. (5) with the damped inverse of eqs. (6)-(7); masked columns give eq. (10).
#include "cms/core/task_priority.hpp"

#include "cms/core/damped_inverse.hpp"
#include "cms/core/work_counters.hpp"

namespace cms::core {

TaskPriorityResult task_priority(const Mat6& J, const Vec6& w, JointMask free, double eps,
                                 double lambda_max) noexcept {
  CMS_WORK_COUNT(task_priority_calls += 1);
  Mat6 Ju = J;
  for (int i = 0; i < kJoints; ++i) {
    if (!has_joint(free, i)) Ju.col(i).setZero();
  }
  TaskJac<kTaskA> JA;
  JA << Ju.row(3), Ju.row(4);
  TaskJac<kTaskB> JB;
  JB << Ju.row(0), Ju.row(1), Ju.row(2), Ju.row(5);
  Eigen::Matrix<double, kTaskA, 1> wA(w(3), w(4));
  Eigen::Matrix<double, kTaskB, 1> wB(w(0), w(1), w(2), w(5));

  const auto svdA = jacobi_svd(JA);
  const Eigen::Matrix<double, kJoints, kTaskA> JAp = damped_pinv(svdA, eps, lambda_max);
  const Vec6 uA = JAp * wA;
  const TaskJac<kTaskB> C = JB * (Mat6::Identity() - JAp * JA);  // coupling matrix
  const auto svdC = jacobi_svd(C);
  const Eigen::Matrix<double, kJoints, kTaskB> Cp = damped_pinv(svdC, eps, lambda_max);

  TaskPriorityResult r;
  r.u = uA + Cp * (wB - JB * uA);
  for (int i = 0; i < kJoints; ++i) {
    if (!has_joint(free, i)) r.u(i) = 0.0;
  }
  r.sigma_P = min_singular_value(svdA);
  r.sigma_S = min_singular_value(svdC);
  return r;
}

}  // namespace cms::core
