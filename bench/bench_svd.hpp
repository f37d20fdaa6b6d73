// Accuracy of the three 6x6 SVDs on the benchmark's own Jacobians, printed next to the timings
// (the speed comparison is only meaningful at equal accuracy).
#pragma once

#include <array>

namespace cms::bench {

struct SvdAccuracy {
  double residual = 0.0;       //!< max ||A - U S V^T||_F / ||A||_2
  double orthogonality = 0.0;  //!< max of ||U^T U - I||_F, ||V^T V - I||_F
  double sigma = 0.0;          //!< max |s - s_EigenJacobi| / ||A||_2
  int matrices = 0;
};

//! [hand-rolled, Eigen JacobiSVD, Eigen BDCSVD] over the nominal and near-singular sets.
std::array<SvdAccuracy, 3> svd_accuracy();

}  // namespace cms::bench
