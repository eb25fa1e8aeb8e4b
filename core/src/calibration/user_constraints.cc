#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "calibration/stage_solver.h"
#include "macrocal/number_format.h"
#include "macrocal/observation_graph.h"
#include "macrocal/parameter_mapping.h"
#include "macrocal/robust_loss.h"
#include "macrocal/sparse_least_squares.h"
#include "result_checks.h"

namespace macrocal::calibration_internal {

int32_t MostObserved(const PairObservations& obs, int role,
                     const std::vector<uint8_t>& among) {
  std::vector<int64_t> count(obs.devices.size(), 0);
  for (int64_t i = 0; i < obs.size(); ++i) {
    ++count[role == 0 ? obs.source[i] : obs.target[i]];
  }
  int32_t best = -1;
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    if (!among.empty() && !among[d]) continue;
    // Ties go to the smallest id, so the choice does not depend on the
    // order of the rows.
    if (count[d] > 0 && (best < 0 || count[d] > count[best] ||
                         (count[d] == count[best] &&
                          obs.devices.name(d) < obs.devices.name(best)))) {
      best = d;
    }
  }
  return best;
}

// Residual of every observation under the final values (NaN where a
// parameter it needs is unidentified), and the RMS over those, so that
// multi-stage methods and `none` report the fit of the whole data set.
void FinishResiduals(const PairObservations& obs, const DesignRows& rows,
                     CalibrationResult* result) {
  const int width = rows.num_terms();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  result->residual.assign(obs.size(), nan);
  if (result->robust_weight.empty())
    result->robust_weight.assign(obs.size(), nan);
  if (rows.target.empty()) return;
  const ParameterValues& v = result->values;
  // The RMS residual uses the weights relative to the largest, so that
  // weights of any scale give the same (representable) value.
  double largest_weight = 1;
  if (!obs.weight.empty()) {
    largest_weight = *std::max_element(obs.weight.begin(), obs.weight.end());
  }
  double sum = 0, relative_sum = 0, relative_weights = 0;
  int64_t count = 0;
  for (int64_t i = 0; i < obs.size(); ++i) {
    double prediction = rows.offset[i];
    bool usable = true;
    for (int k = 0; k < width && usable; ++k) {
      const Term& term = rows.terms[k];
      const int32_t d = term.endpoint == 0 ? obs.source[i] : obs.target[i];
      usable = v.usable(d, term.slot);
      prediction += rows.coefficients[i * width + k] * v.value(d, term.slot);
    }
    if (!usable) continue;
    const double r = prediction - rows.target[i];
    result->residual[i] = r;
    const double w = obs.weight_of(i);
    sum += w * r * r;
    relative_sum += (w / largest_weight) * r * r;
    relative_weights += w / largest_weight;
    ++count;
  }
  FitStatistics& st = result->statistics;
  st.rms_residual =
      relative_weights > 0 ? std::sqrt(relative_sum / relative_weights) : 0.0;
  if (result->method == Method::kNone) {
    st.observations = count;
    st.degrees_of_freedom = count;
    st.weighted_rss = st.chi2 = sum;
    st.reduced_chi2 = count > 0 ? sum / static_cast<double>(count) : 0.0;
  }
}

// Resolves the options' holds and priors to (device, slot) keys and puts
// the held values into `values`.
Result<UserConstraints> ResolveUserConstraints(
    const Model& model, const PairObservations& obs,
    const CalibrationOptions& options, ParameterValues* values) {
  UserConstraints user;
  const int slots = model.num_parameters();
  const int32_t n = obs.devices.size();
  const auto& specs = model.parameters();
  auto select = [&](const std::string& device, const std::string& parameter,
                    const char* what, std::vector<int32_t>* devices,
                    std::vector<int>* slot_list) -> Status {
    devices->clear();
    slot_list->clear();
    if (device.empty()) {
      for (int32_t d = 0; d < n; ++d) devices->push_back(d);
    } else {
      const int32_t d = obs.devices.Find(device);
      if (d < 0) {
        return Status(StatusCode::kNotFound,
                      std::string(what) + ": device '" + device +
                          "' is not in the observations");
      }
      devices->push_back(d);
    }
    if (parameter.empty()) {
      for (int s = 0; s < slots; ++s) slot_list->push_back(s);
    } else {
      const int s = model.SlotIndex(parameter);
      if (s < 0) {
        std::string names;
        for (const auto& spec : specs) {
          names += (names.empty() ? "" : ", ") + spec.name;
        }
        return InvalidArgument(std::string(what) + ": model '" + model.name() +
                               "' has no parameter '" + parameter + "' (" +
                               names + ")");
      }
      slot_list->push_back(s);
    }
    return Status::Ok();
  };
  std::vector<int32_t> devices;
  std::vector<int> slot_list;
  const ParameterConstraints constraints = model.constraints();
  if (!options.hold.empty()) {
    user.held.assign(static_cast<size_t>(n) * slots, 0);
    for (const HeldParameter& h : options.hold) {
      if (Status st =
              select(h.device, h.parameter, "hold", &devices, &slot_list);
          !st.ok()) {
        return st;
      }
      if (std::isinf(h.value)) {
        return InvalidArgument("hold: the value of " + h.parameter +
                               " must be finite");
      }
      for (int32_t d : devices) {
        for (int s : slot_list) {
          if (std::find(constraints.fixed_slots.begin(),
                        constraints.fixed_slots.end(),
                        s) != constraints.fixed_slots.end()) {
            if (h.parameter.empty()) continue;  // a whole device: skip it
            return InvalidArgument(
                "hold: " + specs[s].name + " of '" + obs.devices.name(d) +
                "' is already fixed by an option of model '" + model.name() +
                "' (" + model.options().dump() + ")");
          }
          // Slots the model ties to s take the same value.
          std::vector<int> group = {s};
          for (const auto& tie : constraints.tied_slots) {
            if (std::find(tie.begin(), tie.end(), s) != tie.end()) group = tie;
          }
          for (int t : group) {
            const size_t key = static_cast<size_t>(d) * slots + t;
            const double v =
                std::isnan(h.value) ? specs[t].default_value : h.value;
            if (user.held[key] && values->value(d, t) != v) {
              return InvalidArgument(
                  "hold: conflicting values for " + specs[t].name + " of '" +
                  obs.devices.name(d) + "' (" +
                  FormatSignificant(values->value(d, t), 6) + " and " +
                  FormatSignificant(v, 6) + ")" +
                  (group.size() > 1
                       ? "; the model ties it to " +
                             specs[group[0] == t ? group[1] : group[0]].name
                       : std::string()));
            }
            user.held[key] = 1;
            values->value(d, t) = v;
            values->set_status(d, t, ParameterStatus::kAnchored);
          }
        }
      }
    }
  }
  if (!options.priors.empty()) {
    user.any_prior = true;
    user.prior_mean.assign(static_cast<size_t>(n) * slots,
                           std::numeric_limits<double>::quiet_NaN());
    user.prior_weight.assign(static_cast<size_t>(n) * slots, 0.0);
    for (const ParameterPrior& p : options.priors) {
      if (Status st =
              select(p.device, p.parameter, "prior", &devices, &slot_list);
          !st.ok()) {
        return st;
      }
      if (!std::isfinite(p.mean) || !(p.sigma > 0) || !std::isfinite(p.sigma)) {
        return InvalidArgument("prior on " + p.parameter +
                               ": the mean must be finite and sigma a "
                               "positive finite number");
      }
      int64_t on_held = 0;
      for (int32_t d : devices) {
        for (int s : slot_list) {
          const size_t key = static_cast<size_t>(d) * slots + s;
          if (!user.held.empty() && user.held[key]) {
            ++on_held;
            continue;
          }
          user.prior_mean[key] = p.mean;
          user.prior_weight[key] = 1.0 / (p.sigma * p.sigma);
        }
      }
      if (on_held > 0) {
        user.notes.push_back(
            "prior on " + (p.device.empty() ? std::string("*") : p.device) +
            ":" + p.parameter + ": ignored for " + std::to_string(on_held) +
            " held parameter(s) (a hold wins over a prior)");
      }
    }
  }
  return user;
}

}  // namespace macrocal::calibration_internal
