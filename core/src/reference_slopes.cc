// Model::ReferenceSlopes by central differences: every row's residual
// (prediction − target) at reference ± h, h = 1e-6·|reference|, with the
// rows' references moved together (a row's residual depends on its own
// reference only).
#include <cmath>
#include <vector>

#include "macrocal/model.h"

namespace macrocal {
namespace {

// Residual of every row under `rows` at `at` (NaN where a parameter is not
// usable).
std::vector<double> Residuals(const PairObservations& obs,
                              const ParameterValues& at,
                              const DesignRows& rows) {
  const int width = rows.num_terms();
  std::vector<double> r(static_cast<size_t>(obs.size()));
  for (int64_t i = 0; i < obs.size(); ++i) {
    double prediction = rows.offset[i];
    for (int k = 0; k < width; ++k) {
      const Term& term = rows.terms[k];
      const int32_t d = term.endpoint == 0 ? obs.source[i] : obs.target[i];
      prediction += rows.coefficients[i * width + k] * at.value(d, term.slot);
    }
    r[i] = prediction - rows.target[i];
  }
  return r;
}

}  // namespace

Status Model::ReferenceSlopes(const PairObservations& observations,
                              const ParameterValues& at,
                              std::vector<double>* slopes) const {
  if (!observations.has_reference()) {
    return InvalidArgument("reference slopes need a reference on every row");
  }
  PairObservations moved = observations;
  std::vector<double> step(observations.reference.size());
  DesignRows rows;
  std::vector<double> residual[2];
  for (int side = 0; side < 2; ++side) {
    for (size_t i = 0; i < step.size(); ++i) {
      const double d = observations.reference[i];
      // Relative to the reference, so that d − h stays on its side of 0.
      step[i] = d != 0 ? 1e-6 * std::abs(d) : 1e-6;
      moved.reference[i] = side == 0 ? d + step[i] : d - step[i];
    }
    if (Status s = Linearize(moved, at, &rows); !s.ok()) return s;
    if (rows.target.size() != step.size()) {
      return Status(StatusCode::kNumerical,
                    "model '" + name() + "' gave no target for a reference");
    }
    residual[side] = Residuals(moved, at, rows);
  }
  slopes->resize(step.size());
  for (size_t i = 0; i < step.size(); ++i) {
    (*slopes)[i] = (residual[0][i] - residual[1][i]) / (2 * step[i]);
  }
  return Status::Ok();
}

}  // namespace macrocal
