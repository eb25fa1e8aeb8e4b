#include <limits>
#include <string>

#include "macrocal/calibration.h"

namespace macrocal {

const char* ToString(Method method) {
  switch (method) {
    case Method::kNone:
      return "none";
    case Method::kUniform:
      return "uniform";
    case Method::kIterative:
      return "iterative";
    case Method::kMean:
      return "mean";
    case Method::kJoint:
      return "joint";
    case Method::kReference:
      return "reference";
  }
  return "unknown";
}

std::vector<Method> AllMethods() {
  return {Method::kNone, Method::kUniform, Method::kIterative, Method::kMean,
          Method::kJoint};
}

Result<Method> ParseMethod(std::string_view name) {
  for (Method m : AllMethods()) {
    if (name == ToString(m)) return m;
  }
  if (name == ToString(Method::kReference)) return Method::kReference;
  return InvalidArgument(
      "unknown method '" + std::string(name) +
      "' (choose none, uniform, iterative, mean or joint; for event models "
      "none, reference or joint)");
}

const char* ToString(GaugePolicy policy) {
  switch (policy) {
    case GaugePolicy::kReference:
      return "reference";
    case GaugePolicy::kSumToZero:
      return "sum-to-zero";
  }
  return "unknown";
}

Result<GaugePolicy> ParseGaugePolicy(std::string_view name) {
  if (name == "reference") return GaugePolicy::kReference;
  if (name == "sum-to-zero") return GaugePolicy::kSumToZero;
  return InvalidArgument("unknown gauge '" + std::string(name) +
                         "' (choose reference or sum-to-zero)");
}

const char* ToString(UncertaintyMode mode) {
  switch (mode) {
    case UncertaintyMode::kAuto:
      return "auto";
    case UncertaintyMode::kOn:
      return "on";
    case UncertaintyMode::kOff:
      return "off";
  }
  return "?";
}

Result<UncertaintyMode> ParseUncertaintyMode(std::string_view name) {
  for (UncertaintyMode m :
       {UncertaintyMode::kAuto, UncertaintyMode::kOn, UncertaintyMode::kOff}) {
    if (name == ToString(m)) return m;
  }
  return InvalidArgument("unknown uncertainty mode '" + std::string(name) +
                         "' (auto, on, off)");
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
