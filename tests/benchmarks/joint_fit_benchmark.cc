// Joint TOF calibration on random geometric networks (≈20 neighbours per
// device, both directions of every pair observed), the peers' rgg_* layout.
// Sizes: 1k, 10k and 100k devices (≈20 observations per device); the 100k
// case is the foundation issue's scale target.
//
//   joint_fit_benchmark --benchmark_filter='JointFit/100000'
#include <benchmark/benchmark.h>

#include <map>

#include "macrocal/calibration.h"
#include "ranging/tof_model.h"
#include "ranging/tof_simulator.h"

namespace {

using macrocal::PairObservations;

const PairObservations& Network(int64_t devices) {
  static std::map<int64_t, PairObservations> cache;
  auto it = cache.find(devices);
  if (it != cache.end()) return it->second;
  macrocal::ranging::SimulationOptions o;
  o.layout = macrocal::ranging::Layout::kRandom;
  o.devices = devices;
  o.seed = 2002;
  auto sim = macrocal::ranging::SimulateTof(o);
  return cache[devices] = macrocal::ranging::SimulationToObservations(*sim);
}

// The joint solve alone (JointFit) and with standard errors of every
// parameter (JointFitWithUncertainty: selected inversion of the factor).
void RunJointFit(benchmark::State& state, macrocal::UncertaintyMode mode) {
  const PairObservations& obs = Network(state.range(0));
  macrocal::ranging::TofModel model({"cm"});
  macrocal::CalibrationOptions options;
  options.uncertainty = mode;
  for (auto _ : state) {
    auto result = macrocal::Calibrate(model, obs, options);
    if (!result.ok()) {
      state.SkipWithError(result.status().message().c_str());
      break;
    }
    benchmark::DoNotOptimize(result->values.raw().data());
  }
  state.counters["observations"] = static_cast<double>(obs.size());
  state.counters["obs_per_s"] =
      benchmark::Counter(static_cast<double>(obs.size()),
                         benchmark::Counter::kIsIterationInvariantRate);
}
void JointFit(benchmark::State& state) {
  RunJointFit(state, macrocal::UncertaintyMode::kOff);
}
void JointFitWithUncertainty(benchmark::State& state) {
  RunJointFit(state, macrocal::UncertaintyMode::kOn);
}
BENCHMARK(JointFit)
    ->Arg(1000)
    ->Arg(10000)
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(JointFitWithUncertainty)
    ->Arg(1000)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
