// The parameter file: what `fit` writes and `apply` reads.
//
// JSON, versioned ("format": "macrocal-parameters", "version": 1): the model
// and its options, the method, the gauge in force per connected component,
// the parameter declarations (name, unit, default, role), one object per
// device with every parameter's value and status (value null when the data
// cannot identify it), and fit statistics. docs/input-format.md describes it.
// The CSV form is long: device,parameter,value,unit,status.
#ifndef MACROCAL_PARAMETER_FILE_H_
#define MACROCAL_PARAMETER_FILE_H_

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/model.h"
#include "macrocal/observations.h"
#include "macrocal/status.h"

namespace macrocal {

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
};

// Reads and validates a parameter file written by ParametersToJson; every
// problem names the file and the JSON location ("-": standard input). A
// device listed twice is an error.
Result<ParameterFile> ReadParameterFile(const std::string& path);
// The same from text in memory; `name` stands for the file in messages.
Result<ParameterFile> ParseParameterFile(std::string_view text,
                                         const std::string& name);
// Checks the file's parameters against the model (names, order).
Status CheckParameterFile(const ParameterFile& file, const Model& model,
                          const std::string& path);

// The file's values re-indexed to the devices of `observations`; devices the
// file does not know get unidentified parameters and are listed in `missing`.
ParameterValues MapParameters(const ParameterFile& file,
                              const PairObservations& observations,
                              std::vector<std::string>* missing);

}  // namespace macrocal

#endif  // MACROCAL_PARAMETER_FILE_H_
