#include "campaign/surrogate/sobol_indices.hpp"

#include <cmath>
#include <random>

#include <fmt/core.h>

#include "campaign/surrogate/low_discrepancy.hpp"
#include "solver/base/error.hpp"

namespace lpbf::surrogate {

namespace {

double variance_of(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const double mean = (a.sum() + b.sum()) / static_cast<double>(a.size() + b.size());
  return ((a.array() - mean).square().sum() + (b.array() - mean).square().sum()) /
         static_cast<double>(a.size() + b.size() - 1);
}

// Indices from the evaluations at rows `rows` of the base samples (all rows, or a bootstrap draw).
void estimate(const Eigen::VectorXd& fA, const Eigen::VectorXd& fB, const Eigen::MatrixXd& fAB,
              const std::vector<Eigen::Index>& rows, Eigen::VectorXd& S, Eigen::VectorXd& ST) {
  const Eigen::VectorXd a = fA(rows), b = fB(rows);
  const double V = variance_of(a, b);
  const auto N = static_cast<double>(rows.size());
  S.resize(fAB.cols());
  ST.resize(fAB.cols());
  for (Eigen::Index i = 0; i < fAB.cols(); ++i) {
    const Eigen::VectorXd ab = fAB(rows, i);
    S[i] = V > 0 ? (b.array() * (ab - a).array()).sum() / N / V : 0.0;
    ST[i] = V > 0 ? (a - ab).squaredNorm() / (2.0 * N) / V : 0.0;
  }
}

}  // namespace

SobolIndices sobol_indices(const BatchFunction& f, const UnitBox& box, std::size_t base_samples, int bootstrap,
                           unsigned seed) {
  const Eigen::Index d = box.dims();
  const auto N = static_cast<Eigen::Index>(base_samples);
  if (N < 16) throw Error(fmt::format("Sobol' indices: need at least 16 base samples, got {}", N));
  const Eigen::MatrixXd P = sobol_points(base_samples, static_cast<std::size_t>(2 * d));
  const Eigen::MatrixXd A = P.leftCols(d), B = P.rightCols(d);
  // One batch for all N (d + 2) points: the surrogate amortises its setup over the batch.
  Eigen::MatrixXd all(N * (d + 2), d);
  all.topRows(N) = A;
  all.middleRows(N, N) = B;
  for (Eigen::Index i = 0; i < d; ++i) {
    Eigen::MatrixXd ABi = A;
    ABi.col(i) = B.col(i);
    all.middleRows(N * (2 + i), N) = ABi;
  }
  const Eigen::VectorXd fall = f(box.from_unit(all));
  if (fall.size() != all.rows()) throw Error("Sobol' indices: the function returned the wrong number of values");
  if (!fall.allFinite()) throw Error("Sobol' indices: the function returned NaN or infinite values");
  const Eigen::VectorXd fA = fall.head(N), fB = fall.segment(N, N);
  Eigen::MatrixXd fAB(N, d);
  for (Eigen::Index i = 0; i < d; ++i) fAB.col(i) = fall.segment(N * (2 + i), N);

  SobolIndices out;
  out.base_samples = base_samples;
  out.evaluations = static_cast<std::size_t>(all.rows());
  out.variance = variance_of(fA, fB);
  std::vector<Eigen::Index> rows(static_cast<std::size_t>(N));
  for (Eigen::Index j = 0; j < N; ++j) rows[static_cast<std::size_t>(j)] = j;
  estimate(fA, fB, fAB, rows, out.first, out.total);

  Eigen::VectorXd s_sum = Eigen::VectorXd::Zero(d), s_sq = Eigen::VectorXd::Zero(d);
  Eigen::VectorXd t_sum = Eigen::VectorXd::Zero(d), t_sq = Eigen::VectorXd::Zero(d);
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<Eigen::Index> pick(0, N - 1);
  Eigen::VectorXd S, ST;
  for (int r = 0; r < bootstrap; ++r) {
    for (auto& row : rows) row = pick(rng);
    estimate(fA, fB, fAB, rows, S, ST);
    s_sum += S;
    s_sq += S.cwiseProduct(S);
    t_sum += ST;
    t_sq += ST.cwiseProduct(ST);
  }
  auto half_width = [&](const Eigen::VectorXd& sum, const Eigen::VectorXd& sq) -> Eigen::VectorXd {
    if (bootstrap < 2) return Eigen::VectorXd::Zero(d);
    const double B = bootstrap;
    return 1.96 * ((sq.array() - sum.array().square() / B) / (B - 1)).max(0.0).sqrt().matrix();
  };
  out.first_ci95 = half_width(s_sum, s_sq);
  out.total_ci95 = half_width(t_sum, t_sq);
  return out;
}

}  // namespace lpbf::surrogate
