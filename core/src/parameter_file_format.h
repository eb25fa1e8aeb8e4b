// The identity of the parameter file's JSON (internal to core): the writer
// (parameter_file_writer.cc) puts it in, the reader (parameter_file.cc)
// checks it.
#ifndef MACROCAL_CORE_SRC_PARAMETER_FILE_FORMAT_H_
#define MACROCAL_CORE_SRC_PARAMETER_FILE_FORMAT_H_

namespace macrocal::parameter_file_internal {

inline constexpr const char* kFormat = "macrocal-parameters";
inline constexpr int kVersion = 1;

}  // namespace macrocal::parameter_file_internal

#endif  // MACROCAL_CORE_SRC_PARAMETER_FILE_FORMAT_H_
