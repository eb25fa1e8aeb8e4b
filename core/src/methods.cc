#include <limits>
#include <string>

#include "macrocal/calibration.h"
#include "macrocal/name_table.h"

namespace macrocal {

namespace {

constexpr NameTable<Method, 7> kMethodNames{{{Method::kNone, "none"},
                                             {Method::kUniform, "uniform"},
                                             {Method::kIterative, "iterative"},
                                             {Method::kMean, "mean"},
                                             {Method::kJoint, "joint"},
                                             {Method::kReference, "reference"},
                                             {Method::kAuto, "auto"}},
                                            "method"};
constexpr NameTable<GaugePolicy, 2> kGaugeNames{
    {{GaugePolicy::kReference, "reference"},
     {GaugePolicy::kSumToZero, "sum-to-zero"}},
    "gauge"};
constexpr NameTable<UncertaintyMode, 3> kUncertaintyNames{
    {{UncertaintyMode::kAuto, "auto"},
     {UncertaintyMode::kOn, "on"},
     {UncertaintyMode::kOff, "off"}},
    "uncertainty mode"};

constexpr NameTable<Termination, 3> kTerminationNames{
    {{Termination::kDirect, "direct"},
     {Termination::kConverged, "converged"},
     {Termination::kIterationLimit, "iteration limit"}},
    "termination"};

}  // namespace

const char* ToString(Method method) { return kMethodNames.Name(method); }
const char* ToString(Termination termination) {
  return kTerminationNames.Name(termination);
}

std::vector<Method> AllMethods() {
  return {Method::kNone, Method::kUniform, Method::kIterative, Method::kMean,
          Method::kJoint};
}

Result<Method> ParseMethod(std::string_view name) {
  return kMethodNames.Parse(name);
}

const char* ToString(GaugePolicy policy) { return kGaugeNames.Name(policy); }

Result<GaugePolicy> ParseGaugePolicy(std::string_view name) {
  return kGaugeNames.Parse(name);
}

const char* ToString(UncertaintyMode mode) {
  return kUncertaintyNames.Name(mode);
}

Result<UncertaintyMode> ParseUncertaintyMode(std::string_view name) {
  return kUncertaintyNames.Parse(name);
}

double ParameterUncertainty::Correlation(int32_t device, int a, int b) const {
  const double sa = Sigma(device, a), sb = Sigma(device, b);
  if (!(sa > 0) || !(sb > 0)) return std::numeric_limits<double>::quiet_NaN();
  return Covariance(device, a, b) / (sa * sb);
}

int Model::SlotIndex(const std::string& parameter_name) const {
  return FindParameter(parameters(), parameter_name);
}

}  // namespace macrocal
