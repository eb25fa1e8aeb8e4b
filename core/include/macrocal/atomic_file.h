// AtomicFileWriter: outputs are written completely or not at all.
//
// Content goes to a temporary file in the destination's directory; Commit()
// flushes, closes and renames it over the destination. If Commit() is never
// called (an error part-way), the destructor removes the temporary, so no
// half-written output is ever left behind. The path "-" means standard output
// (written directly, nothing to roll back); so is an existing destination
// that is not a regular file, such as /dev/null or a FIFO, which a rename
// would replace.
//
// A destination that is a symbolic link is followed (link by link, as far as
// it goes): the temporary is created beside the file the link points to and
// renamed onto that file, so the link stays a link. A dangling link creates
// the file it names.
//
// The temporary is named ".NAME.tmp.PID.N" (NAME the destination's file
// name, PID this process, N a counter). It is registered with the signal
// handler of signal_cleanup.h, which removes it on SIGINT, SIGTERM or SIGHUP.
// A process killed outright (SIGKILL) leaves its temporary behind: every
// writer first removes the files ".NAME.tmp.PID.N" beside its destination
// whose PID is no longer a running process (kill(PID, 0) fails with ESRCH).
#ifndef MACROCAL_ATOMIC_FILE_H_
#define MACROCAL_ATOMIC_FILE_H_

#include <fstream>
#include <memory>
#include <ostream>
#include <string>

#include "macrocal/status.h"

namespace macrocal {

class AtomicFileWriter {
 public:
  // Opens the temporary; check status() before writing.
  explicit AtomicFileWriter(std::string path);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  const Status& status() const { return status_; }
  std::ostream& stream();
  // Makes the output visible under its final name. kIoError on failure (the
  // destination is then untouched).
  Status Commit();

 private:
  void OpenDirect();

  std::string path_;
  std::string target_path_;  // path_ with its symbolic links followed
  std::string temp_path_;
  std::ofstream file_;
  bool to_stdout_ = false;
  bool direct_ = false;       // a device or FIFO (e.g. /dev/null): no rename
  bool temp_exists_ = false;  // temp_path_ is on disk and ours to remove
  bool committed_ = false;
  int temp_slot_ = -1;  // RegisterTempFile's slot, -1: none
  Status status_;
};

// Writes `content` to `path` atomically.
Status WriteFileAtomically(const std::string& path, const std::string& content);

}  // namespace macrocal

#endif  // MACROCAL_ATOMIC_FILE_H_
