// ModelRegistry: models by name, created with options.
//
// Plugins register a factory under a name ("tof"); the program creates a model
// from that name and a JSON object of options (the same object is stored in
// the parameter file, so `apply` rebuilds exactly the model that was fitted).
// Registration is explicit (RegisterBuiltinModels in plugins/), no static
// initialisers.
#ifndef MACROCAL_MODEL_REGISTRY_H_
#define MACROCAL_MODEL_REGISTRY_H_

#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "macrocal/model.h"
#include "macrocal/status.h"

namespace macrocal {

class ModelRegistry {
 public:
  using Factory =
      std::function<Result<std::unique_ptr<Model>>(const nlohmann::json&)>;

  Status Register(const std::string& name, std::string summary, Factory f);
  Result<std::unique_ptr<Model>> Create(const std::string& name,
                                        const nlohmann::json& options) const;
  std::vector<std::string> Names() const;
  const std::string& Summary(const std::string& name) const;

 private:
  struct Entry {
    std::string summary;
    Factory factory;
  };
  std::map<std::string, Entry> entries_;
};

}  // namespace macrocal

#endif  // MACROCAL_MODEL_REGISTRY_H_
