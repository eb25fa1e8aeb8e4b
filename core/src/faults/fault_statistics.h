// The tests of fault detection (internal to core/src/faults; faults.h says
// what they mean): the global χ² test, the w-test of every reading, the
// test of every device role and the kind of fault its residuals suggest.
#ifndef MACROCAL_CORE_SRC_FAULTS_FAULT_STATISTICS_H_
#define MACROCAL_CORE_SRC_FAULTS_FAULT_STATISTICS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "macrocal/faults.h"

namespace macrocal::faults_internal {

// Upper tail of χ² with `dof` degrees of freedom at x.
double ChiSquaredUpperTail(double x, double dof);

// Readings of one sign that make a device's errors one-sided (NLOS-like):
// 7 symmetric errors are all of one sign with probability 2^-6 ≈ 0.016.
inline constexpr int kOneSided = 7;
// Two-sided tail of the standard normal at |z|.
double NormalTwoSidedTail(double z);
// The Šidák per-test level for a family-wise α over `tests` tests.
double SidakLevel(double alpha, int64_t tests);
// |z| with two-sided tail `level`.
double NormalTwoSidedQuantile(double level);

// One fitted round, per observation of the dataset (NaN where unused).
struct RoundResiduals {
  std::vector<double> residual;  // model units
  std::vector<double> weight;    // w_i of the fit
  std::vector<double> leverage;
  // Every observation's residual at the round's parameters, excluded ones
  // included (NaN where a parameter it needs is not usable).
  std::vector<double> predicted;
  int64_t dof = 0;
};

// The tests of a round.
struct RoundTests {
  GlobalTest global;
  std::vector<double> w;           // standardised residual, NaN: untested
  std::vector<double> redundancy;  // 1 − h
  std::vector<uint8_t> testable;
  int64_t num_testable = 0;
  double reading_level = 0;      // Šidák level per reading
  double reading_threshold = 0;  // |w| that rejects
};

// σ: 1 a priori, else 1.4826 × median |u| over the testable readings.
RoundTests TestRound(const RoundResiduals& round, const FaultOptions& options,
                     bool a_priori);

// One device in one role: the readings it plays that role in.
struct DeviceRole {
  int32_t device = 0;
  int role = 0;
  std::vector<int64_t> readings;
};

// Its test over the testable readings of `tests`; `raw` the raw value of
// every reading (kind "gain"), `time` its time (kinds "step" and "drift";
// empty: none), `stuck` whether its readings never vary while its events
// do.
DeviceTest TestDeviceRole(const DeviceRole& role, const RoundResiduals& round,
                          const RoundTests& tests,
                          const std::vector<double>& raw,
                          const std::vector<double>& time, bool stuck);

}  // namespace macrocal::faults_internal

#endif  // MACROCAL_CORE_SRC_FAULTS_FAULT_STATISTICS_H_
