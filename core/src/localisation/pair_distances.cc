#include "localisation/pair_distances.h"

#include <ceres/ceres.h>

#include <cmath>
#include <limits>
#include <map>
#include <utility>

namespace macrocal::localisation_internal {
namespace {

template <int kDim>
struct RangeResidual {
  double range;
  template <typename T>
  bool operator()(const T* a, const T* b, T* residual) const {
    T sum(1e-24);  // keeps the derivative finite for coincident points
    for (int k = 0; k < kDim; ++k) sum += (a[k] - b[k]) * (a[k] - b[k]);
    residual[0] = sqrt(sum) - range;
    return true;
  }
};

// The same with the range mapped by one affine function for all pairs,
// affine[0]·range + affine[1] (a uniform calibration of the ranges).
template <int kDim>
struct AffineRangeResidual {
  double range;
  template <typename T>
  bool operator()(const T* a, const T* b, const T* affine, T* residual) const {
    T sum(1e-24);
    for (int k = 0; k < kDim; ++k) sum += (a[k] - b[k]) * (a[k] - b[k]);
    residual[0] = sqrt(sum) - (affine[0] * range + affine[1]);
    return true;
  }
};

template <int kDim>
ceres::CostFunction* RangeCost(double range, bool affine) {
  if (affine) {
    return new ceres::AutoDiffCostFunction<AffineRangeResidual<kDim>, 1, kDim,
                                           kDim, 2>(
        new AffineRangeResidual<kDim>{range});
  }
  return new ceres::AutoDiffCostFunction<RangeResidual<kDim>, 1, kDim, kDim>(
      new RangeResidual<kDim>{range});
}

}  // namespace

// Levenberg–Marquardt on the positions alone, anchors fixed. Returns the
// final cost Σ r² (Ceres reports half of it).
double RefinePositions(const std::vector<PairDistance>& pairs, int dim,
                       const std::vector<double>& known,
                       std::vector<double>* pos, double* affine) {
  ceres::Problem::Options problem_options;
  ceres::Problem problem(problem_options);
  for (const PairDistance& p : pairs) {
    double* a = &(*pos)[static_cast<size_t>(p.a) * dim];
    double* b = &(*pos)[static_cast<size_t>(p.b) * dim];
    if (!std::isfinite(a[0]) || !std::isfinite(b[0])) continue;
    ceres::CostFunction* cost = dim == 2 ? RangeCost<2>(p.distance, affine)
                                         : RangeCost<3>(p.distance, affine);
    if (affine) {
      problem.AddResidualBlock(cost, nullptr, a, b, affine);
    } else {
      problem.AddResidualBlock(cost, nullptr, a, b);
    }
  }
  if (problem.NumResidualBlocks() == 0) return 0;
  const int32_t n = static_cast<int32_t>(known.size() / dim);
  for (int32_t d = 0; d < n; ++d) {
    double* p = &(*pos)[static_cast<size_t>(d) * dim];
    if (std::isfinite(known[static_cast<size_t>(d) * dim]) &&
        problem.HasParameterBlock(p)) {
      problem.SetParameterBlockConstant(p);
    }
  }
  ceres::Solver::Options options;
  options.minimizer_type = ceres::TRUST_REGION;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options.linear_solver_type =
      ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)
          ? ceres::SPARSE_NORMAL_CHOLESKY
          : ceres::DENSE_QR;
  options.num_threads = 1;  // the same bytes every run
  options.max_num_iterations = 200;
  options.function_tolerance = 1e-12;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-12;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (!summary.IsSolutionUsable() || !(summary.final_cost >= 0)) {
    return std::numeric_limits<double>::infinity();
  }
  return 2 * summary.final_cost;
}

std::vector<PairDistance> PairMeanDistances(const PairObservations& obs,
                                            const std::vector<double>& d) {
  std::map<std::pair<int32_t, int32_t>, std::pair<double, double>> sum;
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (!(d[i] > 0) || !std::isfinite(d[i])) continue;
    int32_t a = obs.source[i], b = obs.target[i];
    if (a == b) continue;
    if (a > b) std::swap(a, b);
    auto& s = sum[{a, b}];
    s.first += obs.weight_of(i) * d[i];
    s.second += obs.weight_of(i);
  }
  std::vector<PairDistance> out;
  out.reserve(sum.size());
  for (const auto& [key, s] : sum) {
    if (s.second > 0)
      out.push_back({key.first, key.second, s.first / s.second});
  }
  return out;
}

}  // namespace macrocal::localisation_internal
