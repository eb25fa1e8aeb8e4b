// Reports of clock fits and comparisons: text for people, JSON for tools.
// Offsets in the unit of the input times (ns or s), skews in ppm, centres
// (the local time each offset refers to) in the input unit.
#ifndef MACROCAL_PLUGINS_CLOCK_CLOCK_REPORT_H_
#define MACROCAL_PLUGINS_CLOCK_CLOCK_REPORT_H_

#include <nlohmann/json.hpp>
#include <string>

#include "clock/clock_comparison.h"
#include "clock/clock_fit.h"

namespace macrocal::clock {

std::string FitText(const ClockModel& model, const Receptions& receptions,
                    const ClockFit& fit);
nlohmann::ordered_json FitJson(const ClockModel& model,
                               const Receptions& receptions,
                               const ClockFit& fit);
std::string ComparisonText(const ClockModel& model,
                           const Receptions& receptions,
                           const ClockComparison& comparison,
                           const ClockComparisonOptions& options);
nlohmann::ordered_json ComparisonJson(const ClockModel& model,
                                      const Receptions& receptions,
                                      const ClockComparison& comparison,
                                      const ClockComparisonOptions& options);
// "mean of the clocks (sum-to-zero)" or "reference clock".
std::string GaugeName(GaugePolicy gauge);

}  // namespace macrocal::clock

#endif  // MACROCAL_PLUGINS_CLOCK_CLOCK_REPORT_H_
