#include "thicken/resistance_solver.hpp"
#include <string>

namespace thicken {

void DenseResistanceSolver::begin_assembly(int n, const std::vector<std::int64_t>&,
                                           const std::vector<PairIndex>&, bool) {
  R_.setZero(3 * n, 3 * n);
}

void DenseResistanceSolver::add_self(int i, double translation, double rotation) {
  R_(3 * i, 3 * i) += translation;
  R_(3 * i + 1, 3 * i + 1) += translation;
  R_(3 * i + 2, 3 * i + 2) += rotation;
}

void DenseResistanceSolver::add_pair(int, int i, int j, const Mat6& b) {
  const int at[2] = {3 * i, 3 * j};
  for (int a = 0; a < 2; ++a)
    for (int c = 0; c < 2; ++c) R_.block<3, 3>(at[a], at[c]) += b.block<3, 3>(3 * a, 3 * c);
}

void DenseResistanceSolver::end_assembly() { ldlt_.compute(R_); }

SolveStats DenseResistanceSolver::solve(const std::vector<double>& rhs, std::vector<double>& x,
                                        const char* what) {
  const Eigen::Map<const Eigen::VectorXd> b(rhs.data(), rhs.size());
  Eigen::VectorXd sol = ldlt_.solve(b);
  if (ldlt_.info() != Eigen::Success || !sol.allFinite())
    throw SolveError(std::string("dense solve of the ") + what + " system failed");
  x.assign(sol.data(), sol.data() + sol.size());
  return {1, (R_ * sol - b).norm()};
}

void DenseResistanceSolver::multiply(const std::vector<double>& x, std::vector<double>& y) {
  const Eigen::Map<const Eigen::VectorXd> v(x.data(), x.size());
  Eigen::VectorXd r = R_ * v;
  y.assign(r.data(), r.data() + r.size());
}

}  // namespace thicken
