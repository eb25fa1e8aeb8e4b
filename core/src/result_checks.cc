#include "result_checks.h"

#include <cmath>
#include <string>
#include <vector>

#include "macrocal/number_format.h"

namespace macrocal {
namespace {

constexpr size_t kShown = 3;

}  // namespace

Status CheckFiniteResult(const Model& model, const PairObservations& obs,
                         const CalibrationResult& result) {
  std::vector<std::string> bad;
  int64_t count = 0;
  const auto add = [&](std::string what) {
    if (++count <= static_cast<int64_t>(kShown)) bad.push_back(std::move(what));
  };
  const auto& specs = model.parameters();
  const ParameterUncertainty& u = result.uncertainty;
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    for (int s = 0; s < model.num_parameters(); ++s) {
      const std::string name = specs[s].name + "[" + obs.devices.name(d) + "]";
      if (result.values.usable(d, s) &&
          !std::isfinite(result.values.value(d, s))) {
        add(name + " = " + FormatSignificant(result.values.value(d, s), 6));
      }
      if (u.available && std::isinf(u.Sigma(d, s))) {
        add("the standard error of " + name);
      }
    }
  }
  const FitStatistics& st = result.statistics;
  for (const auto& [what, v] :
       {std::pair<const char*, double>{"the RMS residual", st.rms_residual},
        {"chi2", st.chi2},
        {"chi2/dof", st.reduced_chi2}}) {
    if (!std::isfinite(v))
      add(std::string(what) + " = " + FormatSignificant(v, 6));
  }
  for (size_t i = 0; i < result.residual.size(); ++i) {
    if (std::isinf(result.residual[i])) {
      add("the residual of input row " + std::to_string(obs.input_row[i] + 1));
    }
  }
  if (count == 0) return Status::Ok();
  std::string list;
  for (size_t i = 0; i < bad.size(); ++i) list += (i ? ", " : "") + bad[i];
  if (count > static_cast<int64_t>(kShown)) {
    list += " and " + std::to_string(count - static_cast<int64_t>(kShown)) +
            " more";
  }
  return Status(StatusCode::kNumerical,
                "the fit gave results that are not finite numbers (" + list +
                    "): the readings, weights, held values or priors span a "
                    "range the solver cannot represent; rescale them or "
                    "remove the extreme ones");
}

void AddPlausibilityNotes(const Model& model, const PairObservations& obs,
                          CalibrationResult* result) {
  for (std::string& note : model.PlausibilityNotes(obs, result->values)) {
    result->notes.push_back(std::move(note));
  }
  if (result->method == Method::kNone || !obs.has_reference()) return;
  // The model's targets are what it is fitted to: compare the residuals
  // with their own spread (weighted, relative weights).
  DesignRows rows;
  if (!model.Linearize(obs, result->values, &rows).ok() ||
      rows.target.empty()) {
    return;
  }
  double largest = 1;
  if (!obs.weight.empty()) {
    largest = *std::max_element(obs.weight.begin(), obs.weight.end());
  }
  double wsum = 0, mean = 0;
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (std::isnan(result->residual[i])) continue;
    const double w = obs.weight_of(i) / largest;
    wsum += w;
    mean += w * rows.target[i];
  }
  if (!(wsum > 0)) return;
  mean /= wsum;
  double spread2 = 0;
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (std::isnan(result->residual[i])) continue;
    const double w = obs.weight_of(i) / largest;
    spread2 += w * (rows.target[i] - mean) * (rows.target[i] - mean);
  }
  const double spread = std::sqrt(spread2 / wsum);
  const double rms = result->statistics.rms_residual;
  if (spread > 0 && rms > spread) {
    const std::string unit = model.residual_unit();
    result->notes.push_back(
        "the fit looks implausible: its RMS residual (" +
        FormatSignificant(rms, 6) + " " + unit +
        ") exceeds the spread of the values it is fitted to (" +
        FormatSignificant(spread, 6) + " " + unit +
        "), so the model predicts them worse than their mean would; check "
        "that the model and its units suit these data");
  }
}

}  // namespace macrocal
