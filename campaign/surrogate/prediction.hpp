#pragma once
// What every surrogate returns for a batch of query points.
#include <Eigen/Dense>

namespace lpbf::surrogate {

struct Prediction {
  Eigen::VectorXd mean;      // physical units of the response
  Eigen::VectorXd variance;  // of the predicted mean (GP: latent function, noise excluded), units^2
};

}  // namespace lpbf::surrogate
