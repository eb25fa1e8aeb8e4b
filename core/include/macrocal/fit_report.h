// The outputs of a fit (FitOutcome, fit_request.h), for every model:
//
// - the readable report (what `macrocal fit` prints on stdout): the method
//   and its stages, the gauge of every connected component, the fit
//   statistics and solver (with timings: this report is not meant to be
//   byte-identical run to run; parameter files are), the uncertainty scale,
//   the notes, the model's own section (ReportSection), and one line per
//   device with every parameter as value ± σ and its status when not
//   estimated;
// - the parameter file (JSON, parameter_file.h) and its CSV form; after
//   fault exclusion the JSON also has "excluded" (ExcludedFaultsJson,
//   faults.h) and the report says what was excluded; the CSV form has the
//   values only;
// - the residuals: every input row with its residual (and robust weight for
//   pair models), all input columns kept.
//
// Components that look alike (same size, rank, gauge directions and what
// fixes them) share one line with their count and the first few component
// numbers, so 100 000 disjoint pairs make one line, not 100 000.
#ifndef MACROCAL_FIT_REPORT_H_
#define MACROCAL_FIT_REPORT_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/fit_request.h"
#include "macrocal/parameter_file.h"
#include "macrocal/status.h"

namespace macrocal {

std::string FitReportText(const FitOutcome& fit);
// One line of wall times: the steps of Fit (FitTimings), the solver's split
// and the caller's own report and write times, in seconds.
std::string FitTimingsText(const FitOutcome& fit, double report_seconds,
                           double write_seconds);
nlohmann::json FitParametersJson(const FitOutcome& fit);
// FitParametersJson(fit) as the text of a parameter file
// (ParametersToJsonText).
std::string FitParametersJsonText(const FitOutcome& fit);
std::string FitParametersCsv(const FitOutcome& fit);
// kInvalidArgument after aggregation (rows are no longer the input's).
Result<std::string> FitResidualsCsv(const FitOutcome& fit);
// The parameter-file content of a fit, for either kind of model; its "fit"
// section carries FitNoiseScale as noise_scale.
ParameterReport FitParameterReport(const FitOutcome& fit);
// The fit's robust noise scale of √w × residual (the residual unit when
// every weight is 1): 1.4826 × the median |√w_i r_i| over the fitted rows ×
// √(n / dof), the mean redundancy of the rows being dof / n; NaN without
// degrees of freedom. What `faults --params` takes as σ by default.
double FitNoiseScale(const FitOutcome& fit);

// The gauge lines of the report, one per kind of component (see above),
// each starting with two spaces and without a line break.
std::vector<std::string> GaugeReportLines(const CalibrationResult& result);

}  // namespace macrocal

#endif  // MACROCAL_FIT_REPORT_H_
