// The interface through which the dynamics reach a linear solver for the resistance problem
// R_FU Ṽ = b (model.md §2, §7): 3 unknowns per particle (Ũx, Ũy, W̃), one 3×3 block per
// particle and one 6×6 block per pair. solver/ implements it with PETSc; tests may use the
// dense Eigen one below. The integrator never sees which.
#pragma once
#include "thicken/pairs.hpp"
#include "thicken/types.hpp"
#include <stdexcept>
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

class ResistanceSolver {
 public:
  virtual ~ResistanceSolver() = default;
  // Starts a new matrix for n particles; `pattern` lists every pair that may get a block.
  // pattern_changed = false promises the same list as last time (the nonzero structure and
  // any symbolic factorisation can be reused).
  virtual void begin_assembly(int n, const std::vector<PairIndex>& pattern, bool pattern_changed) = 0;
  // Adds to the diagonal block of particle i (translation, rotation drag).
  virtual void add_self(int i, double translation, double rotation) = 0;
  // Adds a pair's 6×6 block (DOFs of i then j), pair = index into the pattern.
  virtual void add_pair(int pair, int i, int j, const Mat6& block) = 0;
  virtual void end_assembly() = 0;
  // Solves R x = rhs (x is the initial guess on entry). `what` names the system in errors.
  virtual SolveStats solve(const std::vector<double>& rhs, std::vector<double>& x,
                           const char* what) = 0;
  // y = R x
  virtual void multiply(const std::vector<double>& x, std::vector<double>& y) = 0;
};

// Dense reference implementation (Eigen LDLᵀ), for tests and tiny systems.
class DenseResistanceSolver : public ResistanceSolver {
 public:
  void begin_assembly(int n, const std::vector<PairIndex>&, bool) override;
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
