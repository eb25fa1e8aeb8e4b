// The readable report of a fit (what `macrocal fit` prints on stdout): the
// method and its stages, the gauge of every connected component, the fit
// statistics and solver (with timings: this report is not meant to be
// byte-identical run to run; parameter files are), the uncertainty scale,
// the notes, and one line per device with every parameter as value ± σ and
// its status when not estimated.
//
// Components that look alike (same size, rank, gauge directions and what
// fixes them) share one line with their count and the first few component
// numbers, so 100 000 disjoint pairs make one line, not 100 000.
#ifndef MACROCAL_FIT_REPORT_H_
#define MACROCAL_FIT_REPORT_H_

#include <string>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/model.h"
#include "macrocal/observations.h"

namespace macrocal {

std::string FitReportText(const Model& model,
                          const PairObservations& observations,
                          const CalibrationResult& result);

// The gauge lines of the report, one per kind of component (see above),
// each starting with two spaces and without a line break.
std::vector<std::string> GaugeReportLines(const CalibrationResult& result);

}  // namespace macrocal

#endif  // MACROCAL_FIT_REPORT_H_
