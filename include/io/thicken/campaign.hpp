// A campaign (docs/user-guide.md, "Campaigns"): a YAML description of many `thicken run`s
// (surface conditions × φ × σ̃ × seeds, plus extra single runs), expanded into runs with
// deterministic names, and the state of each run read back from its files. The command that
// launches, follows and submits them is drivers/campaign.cpp.
#pragma once
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace thicken {

// A malformed campaign file: the message starts with "<file>:<line>:" and names the key.
struct CampaignError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Options as (name without '-', value as written), in the order they are passed.
using OptionList = std::vector<std::pair<std::string, std::string>>;

struct CampaignRun {
  std::string name;     // <surface>/<run name>, relative to the campaign directory
  std::string surface;
  std::string phi, stress, seed;  // as written in the file
  OptionList options;   // every `thicken run` option of the run except -output
  double strain = 0;    // the target strain (-strain)
  bool extra = false;   // one of the `extra:` runs
  bool refined = false; // added near a jamming point by the `refine:` rule
};

// `refine:` — a finer φ grid and more seeds near each (surface, σ̃)'s jamming point φ_J, the
// lowest grid φ whose run jammed (above the grid when none did: its top φ plus its last step).
// Decided once every grid run of that (surface, σ̃), first seed, has finished.
struct Refinement {
  bool enabled = false;
  double below = 0.04;          // φ_J − below ≤ φ < φ_J ...
  double step = 0.01;           // ... at multiples of step below φ_J
  double seeds_within = 0.03;   // the extra seeds for φ_J − seeds_within ≤ φ ≤ φ_J
  std::vector<std::string> seeds;
  // Finite size: the `size_points` φ just below φ_J (φ_J − k·step, k = 1 ...), first seed, at
  // N = size_N, for the σ̃ = size_stress of each surface (size_N empty: none).
  std::string size_N, size_stress;
  int size_points = 3;
};

struct Campaign {
  std::string file;                   // the YAML file
  std::string dir;                    // output directory (`dir:`, default: the file's stem)
  std::vector<std::string> surfaces;  // in file order
  std::vector<CampaignRun> runs;      // grid runs (surface, φ, σ̃, seed order), then extras
  Refinement refine;
};

// Parses and expands a campaign; `file` names it in error messages. Throws CampaignError.
Campaign parse_campaign(const std::string& text, const std::string& file);
Campaign read_campaign(const std::string& path);

// `thicken run` arguments for a run whose output is `output` (without .h5).
std::vector<std::string> run_arguments(const CampaignRun& run, const std::string& output);

// ---- state of a run on disk ---------------------------------------------------------------

enum class RunState { pending, running, partial, done, jammed, failed };
const char* to_string(RunState s);

// The runs the `refine:` rule adds, given the state of each run: for each (surface, σ̃) whose
// grid runs (first seed) are all done, jammed or failed, the φ between φ_J − below and φ_J not
// on the grid, then the extra seeds of every φ within seeds_within of φ_J, then the finite-size
// runs; φ stays below the largest -phi allowed. Names as the grid's
// (<surface>/phi<φ>_s<σ̃>_seed<seed>, with _N<N> for the finite-size runs).
std::vector<CampaignRun> refinement_runs(const Campaign& c, const std::function<RunState(const CampaignRun&)>& state);

// What the campaign remembers of a run: <output>.campaign, written after each attempt.
struct RunRecord {
  std::string state;        // the outcome of the last attempt: done | jammed | interrupted | failed
  int exit_status = 0;      // of the last attempt
  double wall = 0;          // seconds over all attempts
  int attempts = 0;
  std::string log_tail;     // of a failed attempt
};
std::string record_path(const std::string& output);  // <output>.campaign
// An absent or unreadable record reads as attempts = 0.
RunRecord read_record(const std::string& output);
void write_record(const std::string& output, const RunRecord& r);  // atomically (rename)

struct RunStatus {
  RunState state = RunState::pending;
  double strain = -1;        // reached (newest readable checkpoint); < 0: unknown
  bool checkpoint = false;   // a checkpoint exists: continue with -restart
  bool run_file = false;     // <output>.h5 exists
  std::string message;       // the run file's state_message: why it jammed or failed
  RunRecord record;
};
// The state of the run with output `output` and target strain `target`, from its lock, run
// file (state attribute), checkpoint (strain) and record. A live lock: running; a run file
// `completed` with a checkpoint at the target, or `jammed`: done or jammed; a failed record
// (or run file `failed`): failed; a checkpoint: partial; else pending.
RunStatus run_status(const std::string& output, double target);

// The last `lines` lines of a text file ("" when unreadable).
std::string file_tail(const std::string& path, int lines);

}  // namespace thicken
