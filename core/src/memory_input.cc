#include "macrocal/memory_input.h"

#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <utility>

namespace macrocal {
namespace {

// NUL first: no file path can start with it.
const std::string& Prefix() {
  static const std::string prefix("\0memory:", 8);
  return prefix;
}

struct Inputs {
  std::mutex mutex;
  std::map<std::string, std::shared_ptr<const std::string>> texts;
  uint64_t next = 0;
};

Inputs& Registered() {
  static Inputs* inputs = new Inputs();  // never destroyed: safe at exit
  return *inputs;
}

}  // namespace

MemoryInput::MemoryInput(std::string name, std::string text)
    : name_(std::move(name)) {
  Inputs& inputs = Registered();
  auto shared = std::make_shared<const std::string>(std::move(text));
  std::lock_guard<std::mutex> lock(inputs.mutex);
  // <prefix><serial>:<name>; the serial keeps equal names apart.
  path_ = Prefix() + std::to_string(inputs.next++) + ":" + name_;
  inputs.texts.emplace(path_, std::move(shared));
}

MemoryInput::~MemoryInput() {
  Inputs& inputs = Registered();
  std::lock_guard<std::mutex> lock(inputs.mutex);
  inputs.texts.erase(path_);
}

bool IsMemoryInputPath(const std::string& path) {
  return path.compare(0, Prefix().size(), Prefix()) == 0;
}

std::string MemoryInputName(const std::string& path) {
  if (!IsMemoryInputPath(path)) return path;
  const size_t colon = path.find(':', Prefix().size());
  return colon == std::string::npos ? std::string() : path.substr(colon + 1);
}

std::shared_ptr<const std::string> MemoryInputText(const std::string& path) {
  if (!IsMemoryInputPath(path)) return nullptr;
  Inputs& inputs = Registered();
  std::lock_guard<std::mutex> lock(inputs.mutex);
  auto it = inputs.texts.find(path);
  return it == inputs.texts.end() ? nullptr : it->second;
}

}  // namespace macrocal
