// The interface through which the dynamics reach a linear solver for the resistance problem
// R_FU Ṽ = b (model.md §2, §7): 3 unknowns per particle (Ũx, Ũy, W̃), one 3×3 block per
// particle and one 6×6 block per pair. solver/ implements it with PETSc; tests may use the
// dense Eigen one below. The integrator never sees which.
#pragma once
#include "thicken/pairs.hpp"
#include "thicken/types.hpp"
#include <cstdint>
#include <stdexcept>
#include <utility>
#include <vector>

namespace thicken {

struct SolveStats {
  int iterations = 0;
  double residual = 0;  // final residual norm reported by the solver
};

// Thrown when a solve fails or stagnates; says which system and why.
struct SolveError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Thrown when the solver is given an option it cannot honour (a usage error, not a numerical
// fault: a run stops with it before its first step, as for any refused option).
struct SolverOptionError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

class ResistanceSolver {
 public:
  virtual ~ResistanceSolver() = default;
  // Starts a new matrix whose rows on this rank are those of the n particles it owns (local
  // indices 0..n−1; higher local indices are ghosts owned elsewhere). rows[k] is the global
  // block row of local particle k (empty: rows = local indices, one rank). `pattern` lists
  // every pair that may get a block (local indices). pattern_changed = false promises the
  // same list as last time (the nonzero structure and any symbolic factorisation are reused).
  virtual void begin_assembly(int n, const std::vector<std::int64_t>& rows,
                              const std::vector<PairIndex>& pattern, bool pattern_changed) = 0;
  // Adds to the diagonal block of owned particle i (translation, rotation drag).
  virtual void add_self(int i, double translation, double rotation) = 0;
  // Adds a pair's 6×6 block (DOFs of i then j), pair = index into the pattern. Only the
  // blocks in this rank's rows are kept: the rank holding the pair's other row adds those.
  virtual void add_pair(int pair, int i, int j, const Mat6& block) = 0;
  virtual void end_assembly() = 0;
  // Solves R x = rhs for this rank's rows: the first 3n entries of rhs and x (x is the
  // initial guess on entry; entries beyond 3n are left alone). `what` names the system.
  virtual SolveStats solve(const std::vector<double>& rhs, std::vector<double>& x,
                           const char* what) = 0;
  // Solves R x1 = rhs1 and R x2 = rhs2, the same matrix (the two systems of a stress-controlled
  // evaluation); by default one after the other.
  virtual std::pair<SolveStats, SolveStats> solve_two(const std::vector<double>& rhs1, std::vector<double>& x1,
                                                      const char* what1, const std::vector<double>& rhs2,
                                                      std::vector<double>& x2, const char* what2) {
    SolveStats first = solve(rhs1, x1, what1);
    return {first, solve(rhs2, x2, what2)};
  }
  // Relative tolerance of the following solves (iterative solvers): rtol, but at least
  // `looser` times the configured one (set_relative_tolerance(0) restores the configured one).
  virtual void set_relative_tolerance(double /*rtol*/, double /*looser*/ = 1) {}
  // y = R x on this rank's rows (first 3n entries; y is resized to at least 3n).
  virtual void multiply(const std::vector<double>& x, std::vector<double>& y) = 0;
};

// Dense reference implementation (Eigen LDLᵀ), for tests and tiny systems.
class DenseResistanceSolver : public ResistanceSolver {
 public:
  void begin_assembly(int n, const std::vector<std::int64_t>&, const std::vector<PairIndex>&,
                      bool) override;
  void add_self(int i, double translation, double rotation) override;
  void add_pair(int pair, int i, int j, const Mat6& block) override;
  void end_assembly() override;
  SolveStats solve(const std::vector<double>& rhs, std::vector<double>& x, const char* what) override;
  void multiply(const std::vector<double>& x, std::vector<double>& y) override;
  const Eigen::MatrixXd& matrix() const { return R_; }

 private:
  Eigen::MatrixXd R_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
};

}  // namespace thicken
