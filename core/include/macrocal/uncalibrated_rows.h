// Why rows have no calibrated value: the calibration function (Model::
// Calibrate) returns NaN or ±inf for them, and the person applying a
// parameter file needs to know which of three causes it was.
//
//   device unknown          the row's source or target device is not in the
//                           parameter file
//   parameter unidentified  both devices are known, but a parameter of the
//                           row's roles (a source parameter of role 0, a
//                           target parameter of role 1) is unidentified
//   not finite              every parameter the row needs has a value, and
//                           the calibration function still gives no finite
//                           number for the reading (implausible parameters
//                           for it, e.g. a zero path-loss exponent, or an
//                           overflow)
//
// Each cause lists observation rows (indices into the observations) in
// increasing order; a row is counted under the first cause that applies.
#ifndef MACROCAL_UNCALIBRATED_ROWS_H_
#define MACROCAL_UNCALIBRATED_ROWS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "macrocal/model.h"
#include "macrocal/observations.h"
#include "macrocal/parameter_values.h"

namespace macrocal {

struct UncalibratedRows {
  std::vector<int64_t> device_unknown;
  std::vector<int64_t> parameter_unidentified;
  std::vector<int64_t> not_finite;
  // The unidentified parameters those rows need, as "device:parameter",
  // distinct, in the order first met.
  std::vector<std::string> unidentified_parameters;

  int64_t total() const {
    return static_cast<int64_t>(device_unknown.size() +
                                parameter_unidentified.size() +
                                not_finite.size());
  }
};

// `known[d]`: device d of `observations` is in the parameter file;
// `calibrated`: Calibrate's output for `observations` under `values`.
UncalibratedRows ExplainUncalibrated(const Model& model,
                                     const PairObservations& observations,
                                     const ParameterValues& values,
                                     const std::vector<bool>& known,
                                     const std::vector<double>& calibrated);

}  // namespace macrocal

#endif  // MACROCAL_UNCALIBRATED_ROWS_H_
