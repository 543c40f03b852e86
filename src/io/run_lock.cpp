#include "thicken/run_lock.hpp"
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <sstream>
#include <sys/stat.h>
#include <ctime>
#include <utime.h>
#include <unistd.h>

namespace thicken {

namespace {

std::string host_name() {
  char buf[256] = {0};
  gethostname(buf, sizeof buf - 1);
  return buf;
}

// Creates the lock file exclusively; false if it exists.
bool create_exclusive(const std::string& path) {
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
  if (fd < 0) {
    if (errno == EEXIST) return false;
    throw RunLockError("cannot create lock '" + path + "': " + std::strerror(errno) +
                       " (directory missing or not writable?)");
  }
  const std::string who = host_name() + " " + std::to_string(getpid()) + "\n";
  const bool ok = write(fd, who.data(), who.size()) == static_cast<ssize_t>(who.size());
  close(fd);
  if (!ok) {
    unlink(path.c_str());
    throw RunLockError("cannot write lock '" + path + "' (disk full?)");
  }
  return true;
}

// Whether the lock at path is held by a live process: it names one on this host that
// exists, or one elsewhere that touched it within kStaleSeconds. A holder on this host that
// no longer exists left a stale lock (SIGKILL); so did one elsewhere that stopped touching
// it (a job killed on another node).
bool live_holder(const std::string& path, std::string& host, long& pid) {
  std::ifstream in(path);
  in >> host >> pid;
  struct stat st;
  if (stat(path.c_str(), &st) != 0) return false;
  const bool untouched = std::difftime(std::time(nullptr), st.st_mtime) > RunLock::kStaleSeconds;
  const bool dead_here = host == host_name() && pid > 0 &&
                         kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
  return !(untouched || dead_here);
}

}  // namespace

bool RunLock::held(const std::string& output) {
  std::string host;
  long pid = 0;
  return live_holder(output + ".lock", host, pid);
}

RunLock::RunLock(const std::string& output) : path_(output + ".lock") {
  for (int attempt = 0; attempt < 2; ++attempt) {
    if (create_exclusive(path_)) return;
    std::string host;
    long pid = 0;
    if (live_holder(path_, host, pid)) {
      std::ostringstream m;
      m << "output '" << output << "' is in use by process " << pid << " on " << host
        << " (lock " << path_ << "); wait for it, choose another -output, or remove the lock "
        << "if that process is gone";
      throw RunLockError(m.str());
    }
    unlink(path_.c_str());
  }
  throw RunLockError("could not take over the stale lock '" + path_ + "'");
}

void RunLock::refresh() const { utime(path_.c_str(), nullptr); }

RunLock::~RunLock() { unlink(path_.c_str()); }

void RunLock::release(const std::string& output) { unlink((output + ".lock").c_str()); }

}  // namespace thicken
