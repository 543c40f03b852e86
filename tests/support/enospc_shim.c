// LD_PRELOAD library for the full-disk tests (tests/regression/test_faults.cpp): the write
// calls of the C library on a file whose path matches the fnmatch pattern THICKEN_ENOSPC_MATCH
// fail with ENOSPC ("No space left on device"), as on a full file system, while the file
// THICKEN_ENOSPC_ARMED exists (always when that variable is unset), and, when
// THICKEN_ENOSPC_RANK is set, only in the MPI process of that rank (OMPI_COMM_WORLD_RANK).
// Other files, and writes through stdio (which calls the C library's write internally), are
// not affected.
// Two settings act right after the process's first successful rename onto a path whose absolute
// form matches their pattern (e.g. its first checkpoint), so that a test applies a fault at
// that exact point instead of racing the run with a poll: THICKEN_STOP_AFTER_RENAME stops the
// process (SIGSTOP), THICKEN_ARM_AFTER_RENAME creates the file THICKEN_ENOSPC_ARMED (which
// arms every process of an MPI run).
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fnmatch.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <signal.h>
#include <sys/uio.h>
#include <unistd.h>

static int full(int fd) {
  const char* match = getenv("THICKEN_ENOSPC_MATCH");
  const char* armed = getenv("THICKEN_ENOSPC_ARMED");
  const char* only = getenv("THICKEN_ENOSPC_RANK");
  const char* rank = getenv("OMPI_COMM_WORLD_RANK");
  struct stat st;
  if (!match || (armed && stat(armed, &st) != 0) || (only && (!rank || strcmp(only, rank) != 0))) return 0;
  char link[64], path[4096];
  snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  const ssize_t n = readlink(link, path, sizeof path - 1);
  if (n <= 0) return 0;
  path[n] = '\0';
  if (fnmatch(match, path, 0) != 0) return 0;
  errno = ENOSPC;
  return 1;
}

// The C library's own function of that name.
#define NEXT(name) (__extension__(__typeof__(&name))dlsym(RTLD_NEXT, #name))

ssize_t write(int fd, const void* buf, size_t n) { return full(fd) ? -1 : NEXT(write)(fd, buf, n); }
ssize_t pwrite(int fd, const void* buf, size_t n, off_t at) { return full(fd) ? -1 : NEXT(pwrite)(fd, buf, n, at); }
ssize_t pwrite64(int fd, const void* buf, size_t n, off64_t at) {
  return full(fd) ? -1 : NEXT(pwrite64)(fd, buf, n, at);
}
ssize_t writev(int fd, const struct iovec* v, int k) { return full(fd) ? -1 : NEXT(writev)(fd, v, k); }
ssize_t pwritev(int fd, const struct iovec* v, int k, off_t at) {
  return full(fd) ? -1 : NEXT(pwritev)(fd, v, k, at);
}
ssize_t pwritev64(int fd, const struct iovec* v, int k, off64_t at) {
  return full(fd) ? -1 : NEXT(pwritev64)(fd, v, k, at);
}

// Whether `path` matches the pattern in the variable `name`, the first time only.
static int first_match(const char* name, const char* path, int* done) {
  const char* pattern = getenv(name);
  if (*done || !pattern || fnmatch(pattern, path, 0) != 0) return 0;
  *done = 1;
  return 1;
}

int rename(const char* from, const char* to) {
  const int result = NEXT(rename)(from, to);
  static int armed = 0, stopped = 0;
  char path[4096];
  if (result != 0 || !realpath(to, path)) return result;
  const char* file = getenv("THICKEN_ENOSPC_ARMED");
  if (first_match("THICKEN_ARM_AFTER_RENAME", path, &armed) && file) {
    FILE* f = fopen(file, "w");
    if (f) fclose(f);
  }
  if (first_match("THICKEN_STOP_AFTER_RENAME", path, &stopped)) raise(SIGSTOP);
  return result;
}
