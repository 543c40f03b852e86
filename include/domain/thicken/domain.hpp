// How the dynamics see the spatial decomposition (docs/numerics.md, "Parallel decomposition"): the
// particles this rank owns and the ghosts it holds, the reductions over ranks, and the
// exchanges that keep ghosts equal to their owners. The base class is the one-rank case,
// where every call is trivial; SpatialDomain (spatial_domain.hpp) decomposes across MPI ranks.
//
// The contract the dynamics rely on: ghosts are exact copies of their owners' positions,
// orientations and velocities (so a pair between an owned particle and a ghost is evaluated
// identically on both ranks that hold it), every rank holds every pair touching a particle it
// owns, and a pair is counted in sums over the system by the rank owning its lower id.
#pragma once
#include "thicken/pair_list.hpp"
#include <cstdint>
#include <vector>

namespace thicken {

struct State;

class Domain {
 public:
  virtual ~Domain() = default;
  virtual int ranks() const { return 1; }

  // What this rank sent through the decomposition (ghost refreshes, migrations, the exchanges
  // of a rebuild) and the collectives it took part in, since the last reset; the solver's own
  // messages are PETSc's (-log_view) and the subdomain Cholesky's.
  struct CommStats {
    long messages = 0, collectives = 0;
    double bytes = 0;
  };
  virtual CommStats comm_stats() const { return {}; }
  virtual void reset_comm_stats() {}

  // Reductions over ranks (in place for arrays).
  virtual double sum(double x) const { return x; }
  virtual double max(double x) const { return x; }
  virtual void sum(double*, int) const {}
  virtual void max(double*, int) const {}
  virtual bool any(bool x) const { return x; }

  // Rebuilds the pair list; under a decomposition first migrates the particles that left
  // this rank's subdomain (with the springs of their contacts and the 3-per-particle
  // `fields`, e.g. warm-start solutions), orders the owned particles by id and renews the
  // ghosts. `fields` come back sized 3 × (owned + ghosts).
  virtual void rebuild(State& s, const std::vector<std::vector<double>*>& fields);
  // Copies the owners' positions and orientations into the ghosts.
  virtual void refresh_ghosts(Particles&) const {}
  // Copies the owners' entries of a 3-per-particle field into the ghost entries.
  virtual void refresh_field(std::vector<double>&) const {}
  // PETSc block row of each local particle (owned then ghosts); empty: row = local index.
  virtual const std::vector<std::int64_t>& rows() const { return no_rows_; }

 private:
  std::vector<std::int64_t> no_rows_;
};

// Whether pair q is counted by this rank in sums over the system (stresses, powers, contact
// numbers): pairs are oriented with id_i < id_j, and the owner of i counts them.
inline bool counted_here(const Particles& p, const Pair& q) { return q.i < p.owned(); }

}  // namespace thicken
