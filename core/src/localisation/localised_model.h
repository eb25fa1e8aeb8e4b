// LocalisedModel: a pair model whose known answers are distances
// (Model::reference_is_distance), with every device's position as D more
// parameters: the known answer of every row is replaced by the distance
// ‖p_source − p_target‖ between the two devices' positions. Nonlinear in
// the positions; the core fits it by Gauss–Newton like any nonlinear model.
//
// Slots: the D coordinates first (x, y[, z], in the distance unit of the
// observations, role 0 of both endpoints), then the wrapped model's slots
// in its order. Positions come first so that, when a device's own
// parameters cannot be separated, the core holds the calibration
// parameters before a coordinate (it holds later-declared ones first).
//
// Linearisation of row i at (θ₀, p₀) with d₀ = ‖p_s − p_t‖: the wrapped
// model's rows at reference d₀ give the θ terms and the target; the
// position terms are s·∂d/∂p, s = ∂residual/∂reference
// (Model::ReferenceSlopes), ∂d/∂p_s = (p_s − p_t)/d₀ = −∂d/∂p_t; the offset
// takes −Σ s·∂d/∂p·p₀ so the prediction is exact at p₀.
#ifndef MACROCAL_LOCALISATION_LOCALISED_MODEL_H_
#define MACROCAL_LOCALISATION_LOCALISED_MODEL_H_

#include <string>
#include <vector>

#include "macrocal/model.h"

namespace macrocal::localisation_internal {

class LocalisedModel : public Model {
 public:
  // `start`: starting positions (device × dimension) and `start_values`
  // the wrapped model's starting values, for InitialValues and
  // RestartValues.
  LocalisedModel(const Model& inner, int dimension, std::string unit,
                 std::vector<double> start, ParameterValues start_values);

  int dimension() const { return dim_; }
  const Model& inner() const { return inner_; }
  // The wrapped model's values (its slots) from values of this model.
  ParameterValues InnerValues(const ParameterValues& values) const;
  // Distance between the two devices of every row under `values` (a
  // position without a finite value taken at its start).
  std::vector<double> Distances(const PairObservations& observations,
                                const ParameterValues& values) const;

  std::string name() const override { return inner_.name(); }
  std::vector<std::string> roles() const override { return inner_.roles(); }
  const std::vector<ParameterSpec>& parameters() const override {
    return specs_;
  }
  PairColumns columns() const override { return inner_.columns(); }
  std::vector<GaugeDirection> declared_gauge() const override;
  ParameterConstraints constraints() const override;
  nlohmann::json options() const override { return inner_.options(); }
  Status Linearize(const PairObservations& observations,
                   const ParameterValues& at, DesignRows* rows) const override;
  bool nonlinear() const override { return true; }
  Status InitialValues(const PairObservations& observations,
                       ParameterValues* values) const override;
  // The start (as InitialValues).
  Status RestartValues(const PairObservations& observations,
                       ParameterValues* values) const override;
  std::vector<double> Calibrate(const PairObservations& observations,
                                const ParameterValues& values) const override;
  std::string calibrated_unit() const override {
    return inner_.calibrated_unit();
  }
  std::string residual_unit() const override { return inner_.residual_unit(); }
  void NormalizeGauge(const std::vector<int32_t>& devices,
                      ParameterValues* values) const override;
  std::vector<std::string> PlausibilityNotes(
      const PairObservations& observations,
      const ParameterValues& values) const override;

 private:
  // `observations` with the reference of every row set to `distance`.
  static PairObservations WithReference(const PairObservations& observations,
                                        std::vector<double> distance);

  const Model& inner_;
  int dim_;
  std::vector<ParameterSpec> specs_;
  std::vector<double> start_;
  ParameterValues start_values_;
};

}  // namespace macrocal::localisation_internal

#endif  // MACROCAL_LOCALISATION_LOCALISED_MODEL_H_
