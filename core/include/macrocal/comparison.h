// CompareMethods: the paper's table for any data set.
//
// For each method: the error on the data fitted (the paper's protocol) and
// the error on held-out observations, k-fold over transmitter→receiver pairs
// (every repeated measurement of a pair is in the same fold, so a pair is
// never both fitted and tested). Held-out observations whose devices the
// training folds cannot calibrate have no prediction; coverage says how many.
#ifndef MACROCAL_COMPARISON_H_
#define MACROCAL_COMPARISON_H_

#include <cstdint>
#include <string>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/metrics.h"
#include "macrocal/model.h"
#include "macrocal/observations.h"
#include "macrocal/positions.h"

namespace macrocal {

struct MethodComparison {
  Method method;
  // The method's name, or for joint localisation "anchors:K" (K anchors
  // of the positions file; the file's name when two files have K).
  std::string label;
  bool ok = true;
  std::string message;   // why the method failed on the full data
  ErrorSummary train;    // fitted and evaluated on all observations
  ErrorSummary heldout;  // pooled over the k folds
  int failed_folds = 0;  // folds in which the method could not be fitted
};

struct ComparisonOptions {
  std::vector<Method> methods = AllMethods();
  CalibrationOptions calibration;  // method field ignored
  // Each adds a row: joint localisation and calibration with these known
  // positions (localisation.h), fitted without the truth, which only
  // scores it.
  std::vector<KnownPositions> positions;
  int folds = 5;  // < 2: no held-out evaluation
  uint64_t seed = 1;
};

// Fold (0..folds−1) of every observation, by directed pair, seeded.
std::vector<int> AssignFolds(const PairObservations& observations, int folds,
                             uint64_t seed);

Result<std::vector<MethodComparison>> CompareMethods(
    const Model& model, const PairObservations& observations,
    const ComparisonOptions& options);

}  // namespace macrocal

#endif  // MACROCAL_COMPARISON_H_
