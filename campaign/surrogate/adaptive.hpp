#pragma once
// Adaptive sampling on a GP: where to run the solver next.
//  - max_variance: the points where the surrogate is most uncertain (space filling where the
//    response is hard, since length-scales are anisotropic);
//  - expected_improvement (Jones, Schonlau & Welch 1998) for a goal: minimise or maximise the
//    response, or bring it to a target (EI of -|y - target|, closed form below).
// Batches of N: after each proposal the GP is conditioned on a pretend observation there,
// kriging believer (the GP's own mean) or constant liar (the best observed response; for a
// target, the target), hyper-parameters held (Ginsbourger, Le Riche & Carraro 2010), so the
// next point goes elsewhere.
// Each proposal maximises the acquisition over Sobol' candidates, then polishes the best
// few with NLopt BOBYQA inside the bounds.
#include <cstddef>
#include <string>

#include <Eigen/Dense>

#include "campaign/surrogate/gaussian_process.hpp"

namespace lpbf::surrogate {

enum class Acquisition { MaxVariance, ExpectedImprovement };
enum class Goal { Minimise, Maximise, Target };
enum class BatchLie { KrigingBeliever, ConstantLiar };

struct AcquisitionSpec {
  Acquisition kind = Acquisition::MaxVariance;
  Goal goal = Goal::Minimise;
  double target = 0;  // with Goal::Target, response units
  BatchLie lie = BatchLie::KrigingBeliever;
  std::size_t candidates = 0;  // 0: 512 per input dimension, at least 2048
  std::size_t polish = 4;      // best candidates polished by BOBYQA
};

// Best observed value in the goal's sense: min y, max y, or the y closest to the target.
double best_observed(const Eigen::VectorXd& y, Goal goal, double target);

// EI per point from predictive mean and sd (response units); `best` as from best_observed.
Eigen::VectorXd expected_improvement(const Eigen::VectorXd& mean, const Eigen::VectorXd& sd, Goal goal,
                                     double best, double target);

// N points (rows, physical units) inside `bounds`. When the EI is negligible everywhere (a
// surrogate sure it cannot improve, or a batch whose believed points already hit the target)
// that proposal falls back to the expected feasibility of the target contour (Bichon et al.
// 2008) for a target goal, else (or if that is negligible too) to maximum variance.
Eigen::MatrixXd propose_points(const GaussianProcess& gp, const UnitBox& bounds, std::size_t n,
                               const AcquisitionSpec& spec);

}  // namespace lpbf::surrogate
