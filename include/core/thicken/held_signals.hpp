// Signals held back on this thread while a HeldSignals lives: blocked, so that one that arrives
// stays pending and reaches its handler when the object goes.
//
// Two uses. METIS catches SIGTERM during each of its calls: GKlib, its support library, uses
// SIGTERM as its own error signal (SIGERR), installs a handler for the process and, on
// receiving it, unwinds the call, which returns METIS_ERROR. A SIGTERM from SLURM arriving
// during an ordering or a partition then failed the run (exit 3) instead of stopping it with a
// checkpoint. So every METIS call holds SIGTERM back (MetisCallSignals below). And so that a
// SIGTERM for the process cannot go to another thread meanwhile (where GKlib's handler would
// unwind a call that is not there), main() holds the stop signals while PetscInitialize starts
// MPI's threads, which keep that mask: the stop signals reach the main thread only.
#pragma once
#include <csignal>
#include <initializer_list>
#include <pthread.h>

namespace thicken {

class HeldSignals {
 public:
  explicit HeldSignals(std::initializer_list<int> signals) {
    sigset_t held;
    sigemptyset(&held);
    for (int s : signals) sigaddset(&held, s);
    pthread_sigmask(SIG_BLOCK, &held, &previous_);
  }
  ~HeldSignals() { pthread_sigmask(SIG_SETMASK, &previous_, nullptr); }
  HeldSignals(const HeldSignals&) = delete;
  HeldSignals& operator=(const HeldSignals&) = delete;

 private:
  sigset_t previous_;
};

// Around a METIS call: SIGTERM held back (above), and the handlers of SIGTERM and SIGABRT put
// back as they were. GKlib traps both signals during each call and then reinstalls the
// previous handlers with sysv_signal, i.e. one-shot (SA_RESETHAND | SA_NODEFER): after the
// first METIS call, the first SIGTERM would be handled and a second one, during the stop's
// checkpoint, would kill the process. The handlers are restored before SIGTERM is let through.
class MetisCallSignals {
 public:
  MetisCallSignals() {
    sigaction(SIGTERM, nullptr, &term_);
    sigaction(SIGABRT, nullptr, &abort_);
  }
  ~MetisCallSignals() {
    sigaction(SIGTERM, &term_, nullptr);
    sigaction(SIGABRT, &abort_, nullptr);
  }  // held_ goes after this: a SIGTERM that came meanwhile then reaches the restored handler
  MetisCallSignals(const MetisCallSignals&) = delete;
  MetisCallSignals& operator=(const MetisCallSignals&) = delete;

 private:
  HeldSignals held_{SIGTERM};
  struct sigaction term_, abort_;
};

}  // namespace thicken
