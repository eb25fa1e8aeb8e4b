#include "localisation/localised_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace macrocal::localisation_internal {
namespace {

constexpr const char* kAxes[3] = {"x", "y", "z"};
constexpr double kMinimumDistance = 1e-9;

// Slots InitialValues leaves alone: held by the user (or the anchors) or
// by the model's options.
bool Kept(const ParameterValues& v, int32_t d, int slot) {
  const ParameterStatus s = v.status(d, slot);
  return s == ParameterStatus::kAnchored || s == ParameterStatus::kFixed;
}

}  // namespace

LocalisedModel::LocalisedModel(const Model& inner, int dimension,
                               std::string unit, std::vector<double> start,
                               ParameterValues start_values)
    : inner_(inner),
      dim_(dimension),
      start_(std::move(start)),
      start_values_(std::move(start_values)) {
  for (int a = 0; a < dim_; ++a) {
    ParameterSpec s;
    s.name = kAxes[a];
    s.unit = unit;
    s.role = 0;
    s.description = std::string("position: ") + kAxes[a] +
                    " coordinate in the frame of the anchors";
    specs_.push_back(std::move(s));
  }
  for (const ParameterSpec& s : inner_.parameters()) specs_.push_back(s);
}

ParameterValues LocalisedModel::InnerValues(
    const ParameterValues& values) const {
  std::vector<double> defaults;
  for (const ParameterSpec& s : inner_.parameters())
    defaults.push_back(s.default_value);
  ParameterValues out(values.num_devices(), defaults);
  for (int32_t d = 0; d < values.num_devices(); ++d) {
    for (int s = 0; s < inner_.num_parameters(); ++s) {
      out.value(d, s) = values.value(d, s + dim_);
      out.set_status(d, s, values.status(d, s + dim_));
    }
  }
  return out;
}

std::vector<double> LocalisedModel::Distances(
    const PairObservations& obs, const ParameterValues& values) const {
  // A position without a value (unidentified in an earlier solve) is taken
  // at its start, so that every row stays finite; the core leaves out the
  // rows whose parameters it cannot use.
  const auto coordinate = [&](int32_t device, int axis) {
    const double v = values.value(device, axis);
    return std::isfinite(v) ? v
                            : start_[static_cast<size_t>(device) * dim_ + axis];
  };
  std::vector<double> d(static_cast<size_t>(obs.size()));
  for (int64_t i = 0; i < obs.size(); ++i) {
    double sum = 0;
    for (int a = 0; a < dim_; ++a) {
      const double delta =
          coordinate(obs.source[i], a) - coordinate(obs.target[i], a);
      sum += delta * delta;
    }
    // Coincident positions: a tiny distance instead of 0, which models
    // of distance (a logarithm) refuse.
    d[i] = std::max(std::sqrt(sum), kMinimumDistance);
  }
  return d;
}

PairObservations LocalisedModel::WithReference(const PairObservations& obs,
                                               std::vector<double> distance) {
  PairObservations out = obs;
  out.reference = std::move(distance);
  return out;
}

std::vector<GaugeDirection> LocalisedModel::declared_gauge() const {
  std::vector<GaugeDirection> out = inner_.declared_gauge();
  for (GaugeDirection& g : out) {
    g.coefficients.insert(g.coefficients.begin(), dim_, 0.0);
  }
  return out;
}

ParameterConstraints LocalisedModel::constraints() const {
  ParameterConstraints c = inner_.constraints();
  for (auto& group : c.tied_slots) {
    for (int& s : group) s += dim_;
  }
  for (int& s : c.fixed_slots) s += dim_;
  for (int& s : c.shared_slots) s += dim_;
  return c;
}

Status LocalisedModel::Linearize(const PairObservations& obs,
                                 const ParameterValues& at,
                                 DesignRows* rows) const {
  const std::vector<double> distance = Distances(obs, at);
  const PairObservations moved = WithReference(obs, distance);
  const ParameterValues inner_at = InnerValues(at);
  DesignRows inner_rows;
  if (Status s = inner_.Linearize(moved, inner_at, &inner_rows); !s.ok())
    return s;
  std::vector<double> slope;
  if (Status s = inner_.ReferenceSlopes(moved, inner_at, &slope); !s.ok())
    return s;
  const int inner_width = inner_rows.num_terms();
  const int width = inner_width + 2 * dim_;
  rows->terms.clear();
  for (int a = 0; a < dim_; ++a) rows->terms.push_back({0, a});
  for (int a = 0; a < dim_; ++a) rows->terms.push_back({1, a});
  for (const Term& t : inner_rows.terms) {
    rows->terms.push_back({t.endpoint, t.slot + dim_});
  }
  const int64_t n = obs.size();
  rows->coefficients.assign(static_cast<size_t>(n) * width, 0.0);
  rows->offset = std::move(inner_rows.offset);
  rows->target = std::move(inner_rows.target);
  for (int64_t i = 0; i < n; ++i) {
    double* c = &rows->coefficients[static_cast<size_t>(i) * width];
    for (int k = 0; k < inner_width; ++k) {
      c[2 * dim_ + k] =
          inner_rows.coefficients[static_cast<size_t>(i) * inner_width + k];
    }
    const double d = distance[i];
    // Coincident or unplaced devices: no direction; the row adds nothing on
    // the positions (the core skips rows with unusable parameters).
    if (!(d > 0) || !std::isfinite(slope[i])) continue;
    for (int a = 0; a < dim_; ++a) {
      double ps = at.value(obs.source[i], a);
      double pt = at.value(obs.target[i], a);
      if (!std::isfinite(ps))
        ps = start_[static_cast<size_t>(obs.source[i]) * dim_ + a];
      if (!std::isfinite(pt))
        pt = start_[static_cast<size_t>(obs.target[i]) * dim_ + a];
      const double g = slope[i] * (ps - pt) / d;
      c[a] = g;
      c[dim_ + a] = -g;
      rows->offset[i] -= g * ps - g * pt;
    }
  }
  return Status::Ok();
}

Status LocalisedModel::InitialValues(const PairObservations& /*obs*/,
                                     ParameterValues* values) const {
  for (int32_t d = 0; d < values->num_devices(); ++d) {
    for (int a = 0; a < dim_; ++a) {
      if (Kept(*values, d, a)) continue;
      values->value(d, a) = start_[static_cast<size_t>(d) * dim_ + a];
    }
    for (int s = 0; s < inner_.num_parameters(); ++s) {
      if (Kept(*values, d, s + dim_)) continue;
      values->value(d, s + dim_) = start_values_.value(d, s);
    }
  }
  return Status::Ok();
}

Status LocalisedModel::RestartValues(const PairObservations& obs,
                                     ParameterValues* values) const {
  return InitialValues(obs, values);
}

std::vector<double> LocalisedModel::Calibrate(
    const PairObservations& obs, const ParameterValues& values) const {
  return inner_.Calibrate(obs, InnerValues(values));
}

void LocalisedModel::NormalizeGauge(const std::vector<int32_t>& devices,
                                    ParameterValues* values) const {
  ParameterValues inner_values = InnerValues(*values);
  inner_.NormalizeGauge(devices, &inner_values);
  for (int32_t d : devices) {
    for (int s = 0; s < inner_.num_parameters(); ++s) {
      values->value(d, s + dim_) = inner_values.value(d, s);
    }
  }
}

std::vector<std::string> LocalisedModel::PlausibilityNotes(
    const PairObservations& obs, const ParameterValues& values) const {
  return inner_.PlausibilityNotes(obs, InnerValues(values));
}

}  // namespace macrocal::localisation_internal
