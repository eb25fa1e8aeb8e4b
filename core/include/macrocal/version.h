// The program's version, as every JSON output carries it
// ("macrocal_version"; docs/cli.md "Versions in outputs").
#ifndef MACROCAL_VERSION_H_
#define MACROCAL_VERSION_H_

namespace macrocal {

// "X.Y.Z", the project version of the build.
const char* MacrocalVersion();

}  // namespace macrocal

#endif  // MACROCAL_VERSION_H_
