// `thicken campaign <file.yaml> [run|status|slurm]`: the runs of a campaign file
// (src/io/campaign.cpp) run by a local pool of `thicken run` child processes, their state as
// a table, or a SLURM job-array table for jobscripts/sweep.slurm (docs/user-guide.md,
// "Campaigns").
#include "commands.hpp"
#include "thicken/campaign.hpp"
#include "thicken/checkpoint.hpp"
#include "thicken/options.hpp"
#include "thicken/run_lock.hpp"
#include "thicken/stages.hpp"
#include <petscsys.h>
#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <fnmatch.h>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

extern char** environ;

namespace thicken {

namespace {

const char* kCampaignHelp =
    "thicken campaign <file.yaml> [run|status|slurm] [options]: the runs of a campaign file\n"
    "  run     start the runs not finished yet (continuing those with a checkpoint) in a pool of\n"
    "          local `thicken run` processes, one log <run>.log each; SIGINT/SIGTERM stop them with\n"
    "          checkpoints (exit 75) and a later `run` resumes; with refine: in the file, then the\n"
    "          runs it adds near each jamming point once their grid runs have finished\n"
    "  status  table of the runs: done, jammed, running, partial (strain reached), failed, pending\n"
    "          (the default action)\n"
    "  slurm   write <dir>/slurm-table.txt of the unfinished runs and print the sbatch command\n"
    "          (jobscripts/sweep.slurm)\n"
    "  -campaign_jobs <J>: runs at a time (default: cores / ranks per run)\n"
    "  -campaign_dir <DIR>: output directory (default: dir: of the file, else its stem)\n"
    "  -campaign_ranks <R>: each run under `mpiexec -n R` (mpiexec: $MPIEXEC; default 1, no mpiexec)\n"
    "  -campaign_retry_failed: start failed runs again\n"
    "  -campaign_only <patterns>: only the runs whose names match one of these comma-separated shell\n"
    "          patterns (e.g. 'textured/*' or '*_s100_*'); the others are left as they are\n"
    "exit status: 0 every run done or jammed (status, slurm: 0), 1 failed or unfinished runs or an\n"
    "error, 75 interrupted by a signal\n";

struct Settings {
  std::string file, action = "status", dir;
  int jobs = 0, ranks = 1;
  bool retry_failed = false;
  std::vector<std::string> only;  // -campaign_only: fnmatch patterns of run names (empty: all)
};

Settings read_settings(int argc, char** argv) {
  Settings s;
  std::vector<std::string> bare;
  for (int k = 1; k < argc; ++k)
    if (argv[k][0] != '-' && (k == 1 || argv[k - 1][0] != '-')) bare.push_back(argv[k]);
  if (!bare.empty()) s.file = bare[0];
  if (bare.size() > 1) s.action = bare[1];
  if (bare.size() > 2) throw OptionError("thicken campaign: unexpected argument '" + bare[2] + "'");
  PetscInt v = 0;
  PetscBool set = PETSC_FALSE;
  PetscOptionsGetInt(nullptr, nullptr, "-campaign_jobs", &v, &set);
  if (set && v < 1) throw OptionError("option -campaign_jobs must be >= 1");
  if (set) s.jobs = static_cast<int>(v);
  PetscOptionsGetInt(nullptr, nullptr, "-campaign_ranks", &v, &set);
  if (set && v < 1) throw OptionError("option -campaign_ranks must be >= 1");
  if (set) s.ranks = static_cast<int>(v);
  char buf[PETSC_MAX_PATH_LEN] = "";
  PetscOptionsGetString(nullptr, nullptr, "-campaign_dir", buf, sizeof buf, &set);
  if (set) s.dir = buf;
  PetscOptionsGetString(nullptr, nullptr, "-campaign_only", buf, sizeof buf, &set);
  if (set) {
    std::stringstream list(buf);
    for (std::string pattern; std::getline(list, pattern, ',');)
      if (!pattern.empty()) s.only.push_back(pattern);
    if (s.only.empty()) throw OptionError("option -campaign_only needs one or more patterns, e.g. 'textured/*'");
  }
  PetscBool retry = PETSC_FALSE;
  PetscOptionsGetBool(nullptr, nullptr, "-campaign_retry_failed", &retry, nullptr);
  s.retry_failed = retry;
  if (s.jobs == 0) {
    const long cores = std::max(1L, sysconf(_SC_NPROCESSORS_ONLN));
    s.jobs = std::max(1, static_cast<int>(cores) / s.ranks);
  }
  return s;
}

void make_directories(const std::string& path) {
  for (std::size_t k = 1; k <= path.size(); ++k)
    if (k == path.size() || path[k] == '/') {
      const std::string prefix = path.substr(0, k);
      if (mkdir(prefix.c_str(), 0755) != 0 && errno != EEXIST)
        throw OptionError("cannot create the directory '" + prefix + "': " + std::strerror(errno));
    }
}

std::string output_of(const Settings& s, const CampaignRun& r) { return s.dir + "/" + r.name; }

bool selected(const Settings& s, const CampaignRun& r) {
  if (s.only.empty()) return true;
  for (const std::string& pattern : s.only)
    if (fnmatch(pattern.c_str(), r.name.c_str(), 0) == 0) return true;
  return false;
}

// The campaign with the runs its `refine:` rule adds given the runs' state on disk now (the
// rule sees every grid run), restricted to -campaign_only.
Campaign with_refinement(const Campaign& c, const Settings& s) {
  Campaign out = c;
  for (CampaignRun& r : refinement_runs(c, [&](const CampaignRun& g) { return run_status(output_of(s, g), g.strain).state; }))
    out.runs.push_back(std::move(r));
  out.runs.erase(std::remove_if(out.runs.begin(), out.runs.end(), [&](const CampaignRun& r) { return !selected(s, r); }),
                 out.runs.end());
  if (out.runs.empty() && !s.only.empty())
    throw OptionError("-campaign_only: no run of " + c.file + " matches");
  return out;
}

std::string strain_text(double strain) {
  if (strain < 0) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", strain);
  return buf;
}

std::string self_exe() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw OptionError("cannot find the thicken executable (/proc/self/exe)");
  return std::string(buf, static_cast<std::size_t>(n));
}

// ---- status ---------------------------------------------------------------------------------

struct Counts {
  int by_state[6] = {};
  int total = 0;
  bool finished() const {
    return by_state[static_cast<int>(RunState::done)] + by_state[static_cast<int>(RunState::jammed)] == total;
  }
};

Counts print_status(const Campaign& c, const Settings& s) {
  std::size_t width = 3;
  for (const CampaignRun& r : c.runs) width = std::max(width, r.name.size());
  const int w = static_cast<int>(width);
  std::printf("campaign %s: %zu runs in %s/\n", c.file.c_str(), c.runs.size(), s.dir.c_str());
  std::printf("%-*s  %-8s  %10s  %8s  %9s  %s\n", w, "run", "state", "strain", "target", "wall [s]", "note");
  Counts n;
  std::vector<std::pair<std::string, std::string>> failures;
  for (const CampaignRun& r : c.runs) {
    const std::string out = output_of(s, r);
    const RunStatus st = run_status(out, r.strain);
    ++n.by_state[static_cast<int>(st.state)];
    ++n.total;
    std::string note;
    if (st.state == RunState::failed) {
      note = "exit " + std::to_string(st.record.exit_status) + ", log " + out + ".log";
      failures.emplace_back(r.name, st.record.log_tail);
    } else if (st.state == RunState::jammed) {
      note = st.message;
    } else if (st.record.attempts > 1) {
      note = std::to_string(st.record.attempts) + " attempts";
    }
    char wall[32] = "-";
    if (st.record.attempts > 0) std::snprintf(wall, sizeof wall, "%.1f", st.record.wall);
    std::printf("%-*s  %-8s  %10s  %8s  %9s  %s\n", w, r.name.c_str(), to_string(st.state),
                strain_text(st.strain).c_str(), strain_text(r.strain).c_str(), wall, note.c_str());
  }
  std::printf("%d runs:", n.total);
  for (RunState st : {RunState::done, RunState::jammed, RunState::running, RunState::partial, RunState::failed,
                      RunState::pending})
    std::printf(" %d %s%s", n.by_state[static_cast<int>(st)], to_string(st), st == RunState::pending ? "\n" : ",");
  if (c.refine.enabled)
    std::printf("refine: %zd runs near jamming so far; a (surface, stress) gets its own once its grid runs finish\n",
                std::count_if(c.runs.begin(), c.runs.end(), [](const CampaignRun& r) { return r.refined; }));
  for (const auto& [name, tail] : failures) {
    std::printf("--- %s failed; end of its log:\n", name.c_str());
    std::fputs(tail.empty() ? "(no log)\n" : tail.c_str(), stdout);
  }
  std::fflush(stdout);
  return n;
}

// ---- run: the process pool ------------------------------------------------------------------

volatile std::sig_atomic_t stop_requests = 0;
void on_stop(int) { ++stop_requests; }

// The environment of a child: ours without the variables through which the MPI singleton of
// this process (PMIx server, ess) would make the child join it, keeping the user's settings.
std::vector<std::string> child_environment() {
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) {
    const std::string kv = *e;
    auto starts = [&](const char* p) { return kv.rfind(p, 0) == 0; };
    const bool launcher = starts("PMIX_") || starts("ORTE_") || starts("OPAL_") || starts("PMI_") ||
                          starts("HYDRA_") ||
                          (starts("OMPI_") && !starts("OMPI_ALLOW_RUN_AS_ROOT") &&
                           !(starts("OMPI_MCA_") && !starts("OMPI_MCA_ess") && !starts("OMPI_MCA_orte_") &&
                             !starts("OMPI_MCA_pmix")));
    if (!launcher) env.push_back(kv);
  }
  return env;
}

std::string now_text() {
  char buf[64];
  const std::time_t t = std::time(nullptr);
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", std::localtime(&t));
  return buf;
}

struct Child {
  pid_t pid = -1;
  std::size_t run = 0;
  double start = 0;
  bool stopped = false;  // we forwarded a stop signal
};

class Pool {
 public:
  Pool(const Campaign& c, const Settings& s) : c_(c), s_(s), exe_(self_exe()), env_(child_environment()) {
    const char* m = std::getenv("MPIEXEC");
    mpiexec_ = m && *m ? m : "mpiexec";
  }

  // Runs the queue; returns false when stopped by a signal.
  bool run(std::vector<std::size_t> queue) {
    total_ = queue.size();
    std::reverse(queue.begin(), queue.end());
    while (!queue.empty() || !active_.empty()) {
      if (stop_requests > signalled_) forward_stop();
      while (!stop_requests && !queue.empty() && static_cast<int>(active_.size()) < s_.jobs) {
        launch(queue.back());
        queue.pop_back();
      }
      if (stop_requests) queue.clear();
      reap();
      if (!active_.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return !stop_requests;
  }

 private:
  void launch(std::size_t k) {
    const CampaignRun& r = c_.runs[k];
    const std::string out = output_of(s_, r);
    const RunStatus st = run_status(out, r.strain);
    std::vector<std::string> args = run_arguments(r, out);
    std::string how = "fresh";
    if (st.checkpoint) {
      args.push_back("-restart");
      args.push_back(checkpoint_path(out));
      how = "restart from strain " + strain_text(st.strain);
    } else if (st.run_file) {
      args.push_back("-force");  // a run file without a checkpoint: an attempt killed early
      how = "fresh, replacing an unfinished run file";
    }
    std::vector<std::string> argv;
    if (s_.ranks > 1) argv = {mpiexec_, "-n", std::to_string(s_.ranks)};
    argv.push_back(exe_);
    argv.insert(argv.end(), args.begin(), args.end());
    std::string line;
    for (const std::string& a : argv) line += (line.empty() ? "" : " ") + a;
    const std::string log = out + ".log";
    {
      std::ofstream l(log, std::ios::app);
      l << "==== thicken campaign, " << now_text() << ", attempt " << st.record.attempts + 1 << ": " << line
        << "\n";
    }
    std::vector<char*> cargv, cenv;
    for (std::string& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    for (std::string& e : env_) cenv.push_back(e.data());
    cenv.push_back(nullptr);
    std::fflush(stdout);
    std::fflush(stderr);
    const pid_t pid = fork();
    if (pid < 0) throw OptionError(std::string("cannot start a run: fork: ") + std::strerror(errno));
    if (pid == 0) {
      // Its own process group: a Ctrl-C at the terminal reaches the campaign only, which
      // passes on SIGTERM (a checkpoint) instead.
      setpgid(0, 0);
      const int fd = open(log.c_str(), O_WRONLY | O_APPEND | O_CREAT, 0644);
      const int null = open("/dev/null", O_RDONLY);
      if (fd < 0 || null < 0) _exit(126);
      dup2(null, 0);
      dup2(fd, 1);
      dup2(fd, 2);
      struct sigaction dfl = {};
      dfl.sa_handler = SIG_DFL;
      for (int sig : {SIGINT, SIGTERM, SIGUSR1}) sigaction(sig, &dfl, nullptr);
      if (s_.ranks > 1) {
        environ = cenv.data();
        execvp(cargv[0], cargv.data());
      } else {
        execve(cargv[0], cargv.data(), cenv.data());
      }
      const std::string msg = std::string("thicken campaign: cannot execute ") + cargv[0] + ": " + std::strerror(errno) + "\n";
      if (write(2, msg.data(), msg.size()) < 0) _exit(127);
      _exit(127);
    }
    active_.push_back({pid, k, wall_seconds(), false});
    ++started_;
    std::printf("campaign: [%zu/%zu] start %s (%s)\n", started_, total_, r.name.c_str(), how.c_str());
    std::fflush(stdout);
  }

  void forward_stop() {
    signalled_ = stop_requests;
    if (signalled_ == 1)
      std::printf("campaign: stop requested: the %zu running run(s) write checkpoints and stop; start "
                  "the campaign again to continue\n", active_.size());
    // mpiexec ends the job on SIGTERM but passes SIGUSR1 on; thicken stops on either.
    for (Child& ch : active_) {
      kill(ch.pid, s_.ranks > 1 ? SIGUSR1 : SIGTERM);
      ch.stopped = true;
    }
    std::fflush(stdout);
  }

  void reap() {
    for (std::size_t a = 0; a < active_.size();) {
      int raw = 0;
      const pid_t got = waitpid(active_[a].pid, &raw, WNOHANG);
      if (got == 0 || (got < 0 && errno == EINTR)) {
        ++a;
        continue;
      }
      finish(active_[a], got < 0 ? 127 : WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw));
      active_.erase(active_.begin() + static_cast<std::ptrdiff_t>(a));
    }
  }

  void finish(const Child& ch, int code) {
    const CampaignRun& r = c_.runs[ch.run];
    const std::string out = output_of(s_, r);
    RunRecord rec = read_record(out);
    ++rec.attempts;
    rec.wall += wall_seconds() - ch.start;
    rec.exit_status = code;
    rec.log_tail.clear();
    const RunStatus st = run_status(out, r.strain);
    if (code == 0) {
      rec.state = st.state == RunState::jammed ? "jammed" : "done";
    } else if (code == kExitInterrupted || ch.stopped) {
      // A run stopped by us before it could checkpoint (a signal during its start) counts as
      // interrupted too: it continues from what it has.
      rec.state = "interrupted";
    } else {
      rec.state = "failed";
      rec.log_tail = file_tail(out + ".log", 12);
    }
    write_record(out, rec);
    ++finished_;
    if (rec.state == "failed") {
      std::fprintf(stderr, "campaign: [%zu/%zu] FAILED %s: exit status %d after %.1f s; end of %s.log:\n%s",
                   finished_, total_, r.name.c_str(), code, wall_seconds() - ch.start, out.c_str(),
                   rec.log_tail.c_str());
      std::fflush(stderr);
    } else {
      std::printf("campaign: [%zu/%zu] %s %s: strain %s, %.1f s\n", finished_, total_, rec.state.c_str(),
                  r.name.c_str(), strain_text(st.strain).c_str(), wall_seconds() - ch.start);
      std::fflush(stdout);
    }
  }

  const Campaign& c_;
  const Settings& s_;
  std::string exe_, mpiexec_;
  std::vector<std::string> env_;
  std::vector<Child> active_;
  std::size_t total_ = 0, started_ = 0, finished_ = 0;
  std::sig_atomic_t signalled_ = 0;
};

// Runs the unfinished runs in passes: the grid (and extras), then the runs the `refine:` rule
// adds once the grid runs it depends on have finished, until a pass adds none.
int campaign_run(const Campaign& file, const Settings& s) {
  make_directories(s.dir);
  const RunLock lock(s.dir + "/campaign");  // one `campaign run` per directory
  struct sigaction sa = {};
  sa.sa_handler = on_stop;
  sigemptyset(&sa.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGUSR1}) sigaction(sig, &sa, nullptr);
  for (std::size_t known = 0;;) {
    const Campaign c = with_refinement(file, s);
    if (c.runs.size() == known) break;  // the last pass added no run
    known = c.runs.size();
    std::vector<std::size_t> queue;
    int skipped_done = 0, skipped_failed = 0, skipped_running = 0;
    for (std::size_t k = 0; k < c.runs.size(); ++k) {
      const CampaignRun& r = c.runs[k];
      const RunStatus st = run_status(output_of(s, r), r.strain);
      if (st.state == RunState::done || st.state == RunState::jammed) ++skipped_done;
      else if (st.state == RunState::running) ++skipped_running;
      else if (st.state == RunState::failed && !s.retry_failed) ++skipped_failed;
      else {
        make_directories(output_of(s, r).substr(0, output_of(s, r).find_last_of('/')));
        queue.push_back(k);
      }
    }
    std::printf("campaign %s: %zu runs in %s/: %d finished, %zu to run (%d at a time%s)", c.file.c_str(),
                c.runs.size(), s.dir.c_str(), skipped_done, queue.size(), s.jobs,
                s.ranks > 1 ? (", " + std::to_string(s.ranks) + " ranks each").c_str() : "");
    if (skipped_running) std::printf(", %d running elsewhere", skipped_running);
    if (skipped_failed) std::printf(", %d failed (-campaign_retry_failed starts them again)", skipped_failed);
    std::printf("\n");
    std::fflush(stdout);
    if (!Pool(c, s).run(queue)) {
      print_status(with_refinement(file, s), s);
      std::printf("campaign: interrupted; run `thicken campaign %s run` again to continue\n", c.file.c_str());
      return kExitInterrupted;
    }
  }
  return print_status(with_refinement(file, s), s).finished() ? 0 : 1;
}

// ---- slurm ----------------------------------------------------------------------------------

int campaign_slurm(const Campaign& c, const Settings& s) {
  make_directories(s.dir);
  const std::string table = s.dir + "/slurm-table.txt";
  std::ofstream out(table);
  out << "# thicken campaign " << c.file << " slurm: the unfinished runs, one per array task\n"
      << "# NAME  thicken run options (jobscripts/sweep.slurm adds -output NAME, or -restart)\n";
  int lines = 0;
  for (const CampaignRun& r : c.runs) {
    const std::string name = output_of(s, r);
    const RunStatus st = run_status(name, r.strain);
    if (st.state == RunState::done || st.state == RunState::jammed || st.state == RunState::running ||
        (st.state == RunState::failed && !s.retry_failed))
      continue;
    make_directories(name.substr(0, name.find_last_of('/')));
    std::vector<std::string> args = run_arguments(r, name);
    out << name;
    for (std::size_t k = 1; k + 2 < args.size(); ++k) out << " " << args[k];  // without run and -output
    out << "\n";
    ++lines;
  }
  out.close();
  if (!out) throw OptionError("cannot write '" + table + "'");
  if (lines == 0) {
    std::printf("campaign: nothing to submit: every run is finished, running or failed (%s written empty)\n",
                table.c_str());
    return 0;
  }
  char cwd[4096];
  const std::string here = getcwd(cwd, sizeof cwd) ? std::string(cwd) + "/" : "";
  const std::string abs_table = table[0] == '/' ? table : here + table;
  const std::string home = THICKEN_SOURCE_DIR, exe = self_exe();
  std::string exports = "ALL,TABLE=" + abs_table + ",THICKEN_HOME=" + home + ",THICKEN=" + exe;
  std::string ntasks;
  if (s.ranks > 1) {
    exports += ",LAUNCH=\"srun -n " + std::to_string(s.ranks) + "\"";
    ntasks = " --ntasks=" + std::to_string(s.ranks);
  }
  std::printf("campaign: wrote %s: %d runs\nsubmit from this directory (%s) with\n"
              "  sbatch --array=1-%d%s --export=%s %s/jobscripts/sweep.slurm\n"
              "check a task without running it (DRY_RUN, jobscripts/thicken-job.sh):\n"
              "  DRY_RUN=1 SLURM_ARRAY_TASK_ID=1 TABLE=%s THICKEN_HOME=%s THICKEN=%s bash %s/jobscripts/sweep.slurm\n",
              table.c_str(), lines, here.empty() ? "." : here.c_str(), lines, ntasks.c_str(), exports.c_str(),
              home.c_str(), abs_table.c_str(), home.c_str(), exe.c_str(), home.c_str());
  return 0;
}

}  // namespace

int command_campaign(int argc, char** argv) {
  if (help_requested()) {
    if (is_root()) std::fputs(kCampaignHelp, stdout);
    return 0;
  }
  Settings s = read_settings(argc, argv);
  reject_unused_options();
  if (world_rank_count() > 1)
    throw OptionError("`thicken campaign` is a process pool and runs on one rank; give -campaign_ranks R "
                      "to run each simulation under mpiexec -n R");
  if (s.file.empty())
    throw OptionError("thicken campaign: no campaign file given (thicken campaign <file.yaml> [run|status|slurm])");
  if (s.action != "run" && s.action != "status" && s.action != "slurm")
    throw OptionError("thicken campaign: unknown action '" + s.action + "' (allowed: run, status, slurm)");
  const Campaign c = read_campaign(s.file);
  if (s.dir.empty()) s.dir = c.dir;
  while (s.dir.size() > 1 && s.dir.back() == '/') s.dir.pop_back();
  if (s.action == "run") return campaign_run(c, s);
  if (s.action == "slurm") return campaign_slurm(with_refinement(c, s), s);
  print_status(with_refinement(c, s), s);
  return 0;
}

}  // namespace thicken
