#include "thicken/stop_signals.hpp"
#include "thicken/exit_status.hpp"
#include "thicken/ranks.hpp"
#include "thicken/checkpoint.hpp"
#include <csignal>
#include <cstdio>
#include <unistd.h>

namespace thicken {

namespace {

volatile std::sig_atomic_t stop_signal = 0;
// What a second SIGINT needs, set before the handlers are installed: the lock to remove and
// the checkpoint to name (plain C strings: a signal handler may use only async-signal-safe calls).
char lock_file[4096] = "", restart_hint[4200] = "";

void write_stderr(const char* text) {
  std::size_t n = 0;
  while (text[n]) ++n;
  if (write(STDERR_FILENO, text, n) < 0) return;
}

void on_stop_signal(int sig) {
  if (sig == SIGINT && stop_signal == SIGINT) {
    // A second Ctrl-C: stop now. The last checkpoint (written by rename, never partial) is
    // the restartable state; the lock goes so that the restart is not refused.
    write_stderr("\nthicken: second SIGINT: stopped at once (exit status 130); ");
    write_stderr(restart_hint);
    if (*lock_file) unlink(lock_file);
    _exit(kExitUserInterrupt);
  }
  stop_signal = sig;
  if (sig == SIGINT)
    write_stderr("\nthicken: SIGINT: finishing the step and writing a checkpoint (Ctrl-C again stops at once)\n");
}

const char* signal_name(int sig) { return sig == SIGTERM ? "SIGTERM" : sig == SIGINT ? "SIGINT" : "SIGUSR1"; }

}  // namespace

void install_stop_handlers(const std::string& output, const std::string& lock) {
  std::snprintf(lock_file, sizeof lock_file, "%s", lock.c_str());
  std::snprintf(restart_hint, sizeof restart_hint,
                "continue from the last checkpoint, if any: thicken run -restart %s\n", checkpoint_path(output).c_str());
  struct sigaction sa = {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  for (int sig : {SIGTERM, SIGUSR1, SIGINT}) sigaction(sig, &sa, nullptr);
  // Beyond a file-size limit (ulimit -f) a write then fails with EFBIG and is reported like a
  // full disk, instead of SIGXFSZ ending the process without a word.
  std::signal(SIGXFSZ, SIG_IGN);
}

void StopSignalWatcher::after_step(const StepContext& c) {
  const int signal = max_over_ranks(stop_signal);
  if (!signal) return;
  char strain[32];
  std::snprintf(strain, sizeof strain, "%g", c.state.box.strain);
  stop_ = StopRequest{"interrupted",
                      std::string(signal_name(signal)) + " at strain " + strain +
                          ": continue with: thicken run -restart " + checkpoint_,
                      signal == SIGINT ? kExitUserInterrupt : kExitInterrupted};
}

}  // namespace thicken
