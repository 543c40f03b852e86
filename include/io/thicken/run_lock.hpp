// One run per output name: `<output>.lock` holds the host and PID of the process writing
// `<output>.h5` and its checkpoints, and the holder touches it while it runs. A second
// `thicken run` on the same name is refused; a lock left by a process that no longer exists
// on this host, or not touched for kStaleSeconds (a job killed on another node), is taken over.
#pragma once
#include <stdexcept>
#include <string>

namespace thicken {

struct RunLockError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class RunLock {
 public:
  explicit RunLock(const std::string& output);  // throws RunLockError naming the holder
  ~RunLock();  // removes the lock
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;
  const std::string& path() const { return path_; }
  // Marks the lock as alive (call more often than kStaleSeconds).
  void refresh() const;
  // Whether another process holds the lock of `output` now (a stale lock does not count).
  static bool held(const std::string& output);
  // Removes the lock of `output` from a process other than its holder: a rank that ends the
  // whole job (MPI_Abort) on behalf of rank 0, which holds the lock.
  static void release(const std::string& output);
  static constexpr double kStaleSeconds = 600;

 private:
  std::string path_;
};

}  // namespace thicken
