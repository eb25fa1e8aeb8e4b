// Internal to the auto-calibration (auto_calibration.h): the pieces of its
// quadratic program. Linear forms over the program's unknowns; the map from
// (device, slot) to unknowns; and the report of the directions on one
// device's parameters that no data term sees.
#ifndef MACROCAL_CALIBRATION_AUTO_PROGRAM_H_
#define MACROCAL_CALIBRATION_AUTO_PROGRAM_H_

#include <algorithm>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "calibration/stage_solver.h"
#include "macrocal/model.h"
#include "solver/quadratic_program.h"

namespace macrocal::calibration_internal {

// A linear form Σ x_u · coefficient + constant over the program's unknowns.
struct Form {
  std::vector<std::pair<int32_t, double>> terms;
  double constant = 0;

  void Add(const Form& other, double factor) {
    for (const auto& [u, c] : other.terms) terms.emplace_back(u, factor * c);
    constant += factor * other.constant;
  }
  // Merges repeated unknowns and drops zero coefficients.
  void Normalise() {
    std::sort(terms.begin(), terms.end());
    size_t out = 0;
    for (size_t i = 0; i < terms.size();) {
      double c = 0;
      const int32_t u = terms[i].first;
      for (; i < terms.size() && terms[i].first == u; ++i) c += terms[i].second;
      if (c != 0) terms[out++] = {u, c};
    }
    terms.resize(out);
  }
};

// Unknowns of the program: one per free (device, slot) key, with the
// model's tied and shared slots joined; −1 for keys held at their value.
struct Unknowns {
  std::vector<int32_t> of_key;
  int32_t count = 0;
};

// One unknown per free (device, slot) key, the model's tied and shared slots
// joined; held and fixed keys get none.
Unknowns MapUnknowns(const Model& model, const UserConstraints& user,
                     int32_t num_devices);

// The directions confined to one device's parameters that no row of `data`
// sees (the null space of the device's own block of the data curvature: a
// direction on one device's parameters changes no data term exactly when its
// curvature there is zero; reported below 10⁻³ of the device's largest, in
// unit-diagonal scaling), described in parameter terms ("tx_bias + rx_bias"),
// with the number of devices each holds for.
std::map<std::string, int64_t> InvisibleDirections(
    const std::vector<ParameterSpec>& specs, const Unknowns& unknowns,
    int32_t num_devices, const solver_internal::SparseLinearRows& data);

}  // namespace macrocal::calibration_internal

#endif  // MACROCAL_CALIBRATION_AUTO_PROGRAM_H_
