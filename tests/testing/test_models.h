// Models for tests of core/: small, with no sensor physics, so core tests do
// not depend on a plugin.
//
// ScaleModel: one parameter per device, `scale` (role 0, default 1, unit
// "1"). An observation (source s, target t, value v, reference r) predicts
//   prediction = scale[s] · v · factor       target = r
// and calibrates v to scale[s] · v. There is no intercept and no gauge: every
// transmitter that appears is identified. `factor` (default 1) lets a test
// make coefficients as large as it needs.
#ifndef MACROCAL_TESTS_TESTING_TEST_MODELS_H_
#define MACROCAL_TESTS_TESTING_TEST_MODELS_H_

#include <string>
#include <vector>

#include "macrocal/model.h"

namespace macrocal::testing {

class ScaleModel : public Model {
 public:
  explicit ScaleModel(double factor = 1.0) : factor_(factor) {
    specs_ = {{"scale", "1", 1.0, 0, "multiplies the reading", false}};
  }
  std::string name() const override { return "test-scale"; }
  std::vector<std::string> roles() const override {
    return {"source", "target"};
  }
  const std::vector<ParameterSpec>& parameters() const override {
    return specs_;
  }
  PairColumns columns() const override { return {}; }
  std::vector<GaugeDirection> declared_gauge() const override { return {}; }
  Status Linearize(const PairObservations& obs, const ParameterValues&,
                   DesignRows* rows) const override {
    rows->terms = {{0, 0}};
    rows->coefficients.resize(obs.size());
    rows->offset.assign(obs.size(), 0.0);
    rows->target = obs.reference;
    for (int64_t i = 0; i < obs.size(); ++i) {
      rows->coefficients[i] = obs.value[i] * factor_;
    }
    return Status::Ok();
  }
  std::vector<double> Calibrate(const PairObservations& obs,
                                const ParameterValues& values) const override {
    std::vector<double> out(obs.size());
    for (int64_t i = 0; i < obs.size(); ++i) {
      out[i] = values.value(obs.source[i], 0) * obs.value[i];
    }
    return out;
  }
  std::string calibrated_unit() const override { return "u"; }

 private:
  double factor_;
  std::vector<ParameterSpec> specs_;
};

}  // namespace macrocal::testing

#endif  // MACROCAL_TESTS_TESTING_TEST_MODELS_H_
