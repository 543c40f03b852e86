// Fill-reducing orders of the particles for a sparse Cholesky factorisation of R_FU.
#pragma once
#include "thicken/pairs.hpp"
#include <vector>

namespace thicken {

// METIS nested dissection of the graph of n vertices and edges `pattern` (particles and their
// interacting pairs): the new position of each vertex. Deterministic for a given pattern (so a
// restart orders alike). Throws SolveError if METIS fails.
std::vector<int> nested_dissection(int n, const std::vector<PairIndex>& pattern);

}  // namespace thicken
