// The parameter file: what `fit` writes and `apply` reads.
//
// JSON, versioned ("format": "macrocal-parameters", "version": 1): the model
// and its options, the method, the gauge in force per connected component,
// the parameter declarations (name, unit, default, role), one object per
// device with every parameter's value and status (value null when the data
// cannot identify it), and fit statistics (with the fit's noise scale, which
// `faults --params` tests new readings against). docs/input-format.md describes
// it. The CSV form is long: device,parameter,value,unit,status.
#ifndef MACROCAL_PARAMETER_FILE_H_
#define MACROCAL_PARAMETER_FILE_H_

#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/model.h"
#include "macrocal/observations.h"
#include "macrocal/status.h"

namespace macrocal {

// What a parameter file says, for a model of either kind.
struct ParameterReport {
  std::string model_name;
  nlohmann::json model_options;
  std::string observation_kind;  // "pairs" or "events"
  const std::vector<ParameterSpec>* parameters = nullptr;
  std::vector<std::string> roles;  // by ParameterSpec::role
  const DeviceRegistry* devices = nullptr;
  std::vector<int32_t> component;  // per device
  // Per role, per device: observations in which it plays the role.
  std::vector<std::vector<int64_t>> observations;
  const CalibrationResult* result = nullptr;
  std::string residual_unit;
  bool nonlinear = false;
  nlohmann::json extra_fit = nlohmann::json::object();  // more "fit" fields
  // Model::Derived: written per device beside the parameters.
  DerivedQuantities derived;
};

nlohmann::json ParametersToJson(const ParameterReport& report);
// The same file as text, byte for byte ParametersToJson(report) with the
// top-level keys of `extra` added, dumped with an indent of 2 (invalid
// UTF-8 replaced) and a final newline; it holds one device's object at a
// time instead of all of them (a million devices' objects take gigabytes).
std::string ParametersToJsonText(
    const ParameterReport& report,
    const nlohmann::json& extra = nlohmann::json::object());
std::string ParametersToCsv(const ParameterReport& report);
// The covariance of a fit's parameters for Model::Derived (NaN without
// standard errors); `u` must outlive it.
SlotCovariance DerivedCovariance(const ParameterUncertainty& u);
// The report of a pair model fitted to `observations`.
ParameterReport PairParameterReport(const Model& model,
                                    const PairObservations& observations,
                                    const CalibrationResult& result);

nlohmann::json ParametersToJson(const Model& model,
                                const PairObservations& observations,
                                const CalibrationResult& result);
std::string ParametersToCsv(const Model& model,
                            const PairObservations& observations,
                            const CalibrationResult& result);

struct ParameterFile {
  std::string model;
  nlohmann::json model_options;
  std::vector<std::string> parameter_names;
  std::vector<std::string> devices;
  ParameterValues values;  // indexed like `devices`, slots as the model's
  // The noise scale of the fit (/fit/noise_scale: 1.4826 × the median
  // |√w × residual| × √(observations / dof), in the residual unit × √w) and
  // its χ²/dof (/fit/reduced_chi2); NaN where the file has none (files of
  // older versions have no noise_scale).
  double noise_scale = std::numeric_limits<double>::quiet_NaN();
  double reduced_chi2 = std::numeric_limits<double>::quiet_NaN();
  // The fit's rows and unknowns (/fit/observations, /fit/unknowns); NaN
  // where absent.
  double fit_observations = std::numeric_limits<double>::quiet_NaN();
  double fit_unknowns = std::numeric_limits<double>::quiet_NaN();
};

// Reads and validates a parameter file written by ParametersToJson; every
// problem names the file and the JSON location ("-": standard input). A
// device listed twice is an error.
Result<ParameterFile> ReadParameterFile(const std::string& path);
// The same from text in memory; `name` stands for the file in messages.
Result<ParameterFile> ParseParameterFile(std::string_view text,
                                         const std::string& name);
// Checks the file's parameters against the model (names, order).
Status CheckParameterFile(const ParameterFile& file,
                          const std::string& model_name,
                          const std::vector<ParameterSpec>& specs,
                          const std::string& path);
Status CheckParameterFile(const ParameterFile& file, const Model& model,
                          const std::string& path);

// The file's values re-indexed to the devices of `observations`; devices the
// file does not know get unidentified parameters and are listed in `missing`.
ParameterValues MapParameters(const ParameterFile& file,
                              const PairObservations& observations,
                              std::vector<std::string>* missing);
ParameterValues MapParameters(const ParameterFile& file,
                              const DeviceRegistry& devices,
                              std::vector<std::string>* missing);

}  // namespace macrocal

#endif  // MACROCAL_PARAMETER_FILE_H_
