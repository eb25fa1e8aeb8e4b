#include "macrocal/event_model.h"

namespace macrocal {

int EventModel::SlotIndex(const std::string& parameter_name) const {
  return FindParameter(parameters(), parameter_name);
}

}  // namespace macrocal
