#include "macrocal/version.h"

namespace macrocal {

const char* MacrocalVersion() { return MACROCAL_VERSION; }

}  // namespace macrocal
