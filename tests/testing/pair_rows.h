// Observations written out row by row in a test: (source, target, value,
// reference) tuples, device ids interned in order of first appearance.
#ifndef MACROCAL_TESTS_TESTING_PAIR_ROWS_H_
#define MACROCAL_TESTS_TESTING_PAIR_ROWS_H_

#include <string>
#include <tuple>
#include <vector>

#include "macrocal/observations.h"

namespace macrocal::testing {

using PairRow = std::tuple<std::string, std::string, double, double>;

inline PairObservations Rows(const std::vector<PairRow>& rows) {
  PairObservations obs;
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto& [source, target, value, reference] = rows[i];
    obs.source.push_back(obs.devices.Intern(source));
    obs.target.push_back(obs.devices.Intern(target));
    obs.value.push_back(value);
    obs.reference.push_back(reference);
    obs.input_row.push_back(static_cast<int64_t>(i));
  }
  return obs;
}

}  // namespace macrocal::testing

#endif  // MACROCAL_TESTS_TESTING_PAIR_ROWS_H_
