// The exit statuses of `thicken run` besides 0 (done) and 1 (an error before or outside the
// steps).
#pragma once

namespace thicken {

// A run stopped by a fatal numerical fault (NaN, failed solve).
constexpr int kExitFault = 3;
// A run stopped by SIGTERM or SIGUSR1 after writing its checkpoint: continue it with -restart
// (EX_TEMPFAIL of sysexits.h; jobscripts/ resubmit on it).
constexpr int kExitInterrupted = 75;
// A run stopped by SIGINT (Ctrl-C), after its checkpoint as for SIGTERM, or at once by a
// second SIGINT: 128 + SIGINT, as a shell reports a process ended by it.
constexpr int kExitUserInterrupt = 130;
// A run stopped because its run file could not be written (disk full, file-size limit): the
// last checkpoint is kept; continue with -restart once there is room (EX_IOERR).
constexpr int kExitOutput = 74;

}  // namespace thicken
