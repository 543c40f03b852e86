// The spatial decomposition across MPI ranks (docs/numerics.md, "Parallel decomposition"): slabs
// stacked along y (the gradient direction), cut for equal particle counts, or — where slabs
// would be thinner than the pair reach (-partition auto) or on request (-partition metis) —
// a METIS partition of a grid of cells at least one pair reach wide, weighted by particle
// count, with edges to the neighbour cells including those across the Lees–Edwards
// boundary at the current offset. The Lees–Edwards boundary joins the last slab to the
// first; ghosts keep their owners' wrapped
// coordinates and the nearest-image separation of the box supplies the shift, the image
// index and so the velocity offset, exactly as on one rank.
//
// At each pair-list rebuild, particles that left their slab migrate to the new owner with the
// springs of their contacts; owned particles are ordered by id and numbered contiguously
// across ranks (PETSc rows); every particle within the pair reach of another slab is sent
// there as a ghost. Slabs are recut (cells repartitioned) when the particle counts drift
// apart by more than the balance tolerance.
#pragma once
#include "thicken/domain.hpp"
#include "thicken/params.hpp"
#include "thicken/state.hpp"
#include <mpi.h>
#include <stdexcept>
#include <string>

namespace thicken {

struct DomainError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Every rank's `mine`, concatenated in rank order on rank 0 of comm (empty elsewhere);
// counts (if given) receives each rank's length on rank 0.
std::vector<double> gather_to_root(MPI_Comm comm, const std::vector<double>& mine,
                                   std::vector<int>* counts = nullptr);

// The whole system on one rank, as gathered for output and checkpoints (in id order).
struct GatheredState {
  State state;                  // particles (no ghosts) and the pair list, by id
  std::vector<int> owner;       // rank owning each particle
  std::vector<std::vector<double>> fields;  // the gathered 3-per-particle fields
  double rate = 0;              // the shear rate given to gather
  std::vector<ContactRecord> contacts;  // the contact records given (pair = index into state.pairs)
  explicit GatheredState(const Params& p) : state(p) {}
};

class SpatialDomain : public Domain {
 public:
  SpatialDomain(MPI_Comm comm, const Params& prm);

  int ranks() const override { return size_; }
  int rank() const { return rank_; }
  MPI_Comm comm() const { return comm_; }
  double sum(double x) const override;
  double max(double x) const override;
  void sum(double* x, int n) const override;
  void max(double* x, int n) const override;
  CommStats comm_stats() const override { return stats_; }
  void reset_comm_stats() override { stats_ = {}; }
  bool any(bool x) const override;

  void rebuild(State& s, const std::vector<std::vector<double>*>& fields) override;
  void refresh_ghosts(Particles& p) const override;
  void refresh_field(std::vector<double>& v) const override;
  const std::vector<std::int64_t>& rows() const override { return rows_; }

  // Takes this rank's share of a whole system that every rank holds (a packing, or a
  // checkpoint with its pair list): owned particles by `owner` when given (a checkpoint of
  // the same rank count, with its `partition`), else by a new partition (slabs or cells);
  // the pairs touching them, ghosts and PETSc rows. `fields` (3 per particle of `whole`) are
  // cut alike.
  void distribute(const State& whole, State& local, const std::vector<int>& owner = {},
                  const std::vector<double>& partition = {},
                  const std::vector<std::vector<double>*>& fields = {});
  // The whole system on rank 0 (other ranks get an empty one): owned particles with their
  // `fields`, the pairs each counted once, the shear rate and the `contacts` records if given
  // (an evaluation's, pair = index into local.pairs).
  void gather(const State& local, const std::vector<ContactRecord>* contacts, double rate,
              const std::vector<const std::vector<double>*>& fields, GatheredState& out) const;

  // The partition, for checkpoints. Slabs: y of the boundaries, cuts[r] ≤ y < cuts[r + 1] is
  // rank r's, cuts[0] = 0, cuts[P] = L_y. Cells: {−cells_x, −cells_y, owner of each cell
  // row by row} (the negative head tells the two apart).
  std::vector<double> partition() const;
  bool uses_cells() const { return !cell_owner_.empty(); }
  // max over ranks of owned particles / mean.
  double imbalance(const Particles& p) const;
  // Ghosts held by this rank; particles that left this rank at rebuilds so far.
  int ghost_count() const { return ghost_count_; }
  long migrated() const { return migrated_; }

 private:
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  double range_;              // h_cut + skin: the pair list range (surface gap)
  double balance_tolerance_;
  std::string mode_;           // auto | slabs | metis
  std::vector<double> cuts_;   // slabs
  int cells_x_ = 0, cells_y_ = 0;
  std::vector<int> cell_owner_;  // cells (METIS): rank of each cell, row by row
  std::vector<std::int64_t> rows_;
  int ghost_count_ = 0;
  long migrated_ = 0;
  // Ghost refresh: per rank, the owned local indices sent to it and the ghost slots filled
  // from it, in the same order on both sides.
  std::vector<std::vector<int>> send_, recv_;
  // A refresh's buffers and requests, kept so that the step's refreshes allocate nothing.
  mutable std::vector<double> refresh_out_, refresh_in_, ghost_fields_;
  mutable std::vector<MPI_Request> refresh_requests_;
  mutable CommStats stats_;

  int owner_of(const Box& box, const Vec2& r) const;
  double reach(const Particles& p) const;   // 2 a_max + range: largest centre distance of a pair
  // Whether a particle at r is within one pair reach of rank `rank`'s subdomain.
  bool near(const Box& box, const Vec2& r, int rank, double reach) const;
  void equal_count_cuts(const Particles& p, double Ly);
  // New partition of the owned particles of every rank: slabs, or METIS on cells.
  void partition_anew(const Box& box, const Particles& p, double reach);
  void metis_cells(const Box& box, const Particles& p, double reach);
  int cell_of(const Box& box, const Vec2& r) const;
  void set_partition(const std::vector<double>& saved);
  // All-to-all of double buffers: out[r] goes to rank r; returns what came, by source rank.
  std::vector<std::vector<double>> exchange(const std::vector<std::vector<double>>& out) const;
  // After the ghosts of p are in place (their owners in `ghost_owner`): refresh lists, rows.
  void link_ghosts(Particles& p, const std::vector<int>& ghost_owner);
  // The ghosts' `stride` values of data from their owners, point to point: the ghost lists
  // fix what each pair of ranks sends and in what order.
  void refresh(double* data, int stride) const;
};

}  // namespace thicken
