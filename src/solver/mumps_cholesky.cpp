#include "mumps_cholesky.hpp"
#include "petsc_check.hpp"
#include "ordering.hpp"
#include <algorithm>
#include <exception>
#include <utility>
#include <vector>
#ifdef THICKEN_HAVE_MUMPS
#include <dmumps_c.h>
#endif

namespace thicken {

#ifdef THICKEN_HAVE_MUMPS

namespace {

// MUMPS's control and information arrays are documented 1-based.
constexpr int kInit = -1, kEnd = -2, kAnalyse = 1, kFactorise = 2, kSolve = 3;
int& icntl(DMUMPS_STRUC_C& id, int k) { return id.icntl[k - 1]; }
int infog(const DMUMPS_STRUC_C& id, int k) { return id.infog[k - 1]; }

// INFOG(1) codes of a workspace estimate that was too small (MUMPS users' guide, section
// "Error diagnostics"): the factorisation is retried with a larger ICNTL(14).
bool workspace_error(int code) { return code == -8 || code == -9 || code == -14 || code == -15 || code == -17 || code == -20; }

std::string mumps_error(const char* phase, const DMUMPS_STRUC_C& id) {
  const int code = infog(id, 1);
  std::string what = std::string("MUMPS ") + phase + " failed with INFOG(1) = " + std::to_string(code) +
                     ", INFOG(2) = " + std::to_string(infog(id, 2));
  if (code == -10) what += " (the resistance matrix is not positive definite: a NaN or a negative drag)";
  else if (workspace_error(code) || code == -13) what += " (out of memory)";
  return what;
}

}  // namespace

struct MumpsCholesky::State {
  MPI_Comm comm = MPI_COMM_NULL;
  int rank = 0;
  DMUMPS_STRUC_C id{};
  bool analysed = false, factored = false;
  std::string failure;
  // This rank's entries on and above the diagonal, 1-based global indices (MUMPS's ICNTL(18) = 3).
  std::vector<MUMPS_INT> irn, jcn, perm;  // perm: the host's PERM_IN
  std::vector<double> a;
  VecScatter scatter = nullptr;  // this rank's part of a vector to the host's whole copy
  Vec host = nullptr;
  std::vector<double> columns;  // the host's right-hand sides, then solutions, column by column
  int mumps_ordering = 0;       // ICNTL(7) from -mat_mumps_icntl_7; 0: ours, as PERM_IN

  void call(int job) {
    id.job = job;
    dmumps_c(&id);
  }
  // Reads A's rows into irn/jcn (with_pattern) and a; false if A has another pattern.
  bool read_entries(Mat A, bool with_pattern);
  void apply_options();
  std::string order_on_host(PetscInt rows);
  std::string analyse(Mat A);
  std::string factorise();
  void to_host(Vec v, double* column);
  void from_host(const double* column, Vec v);
  void solve_columns(int count);
};

bool MumpsCholesky::State::read_entries(Mat A, bool with_pattern) {
  PetscInt first, last;
  THICKEN_PETSC_CALL(MatGetOwnershipRange(A, &first, &last));
  if (with_pattern) {
    irn.clear();
    jcn.clear();
    a.clear();
  }
  std::size_t k = 0;
  THICKEN_PETSC_CALL(MatGetRowUpperTriangular(A));  // SBAIJ hands out its rows
  for (PetscInt r = first; r < last; ++r) {
    PetscInt nc;
    const PetscInt* cols;
    const PetscScalar* vals;
    THICKEN_PETSC_CALL(MatGetRow(A, r, &nc, &cols, &vals));
    for (PetscInt e = 0; e < nc; ++e) {
      if (cols[e] < r) continue;  // symmetric: MUMPS takes one triangle (and would sum both)
      if (with_pattern) {
        irn.push_back(static_cast<MUMPS_INT>(r + 1));
        jcn.push_back(static_cast<MUMPS_INT>(cols[e] + 1));
        a.push_back(vals[e]);
      } else if (k < irn.size() && jcn[k] == cols[e] + 1 && irn[k] == r + 1) {
        a[k++] = vals[e];
      } else {
        k = irn.size() + 1;  // another pattern
      }
    }
    THICKEN_PETSC_CALL(MatRestoreRow(A, r, &nc, &cols, &vals));
  }
  THICKEN_PETSC_CALL(MatRestoreRowUpperTriangular(A));
  int same = with_pattern || k == irn.size() ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &same, 1, MPI_INT, MPI_MIN, comm);
  return same == 1;
}

// PERM_IN on the host from irn/jcn of every rank.
std::string MumpsCholesky::State::order_on_host(PetscInt rows) {
  // The block graph (particles and their pairs; unknowns 3p, 3p+1, 3p+2 are particle p), to the
  // host, which orders it and expands the order to the unknowns. Row 3p holds all of particle
  // p's blocks above the diagonal, each as three consecutive entries.
  std::vector<int> edges;
  for (std::size_t k = 0; k < irn.size(); ++k) {
    if ((irn[k] - 1) % 3 != 0) continue;
    const int p = (irn[k] - 1) / 3, q = (jcn[k] - 1) / 3;
    if (p != q && (edges.empty() || edges[edges.size() - 2] != p || edges.back() != q)) {
      edges.push_back(p);
      edges.push_back(q);
    }
  }
  int size = 1, count = static_cast<int>(edges.size());
  MPI_Comm_size(comm, &size);
  std::vector<int> counts(rank == 0 ? size : 0), offsets;
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm);
  std::vector<int> all;
  if (rank == 0) {
    offsets.assign(size, 0);
    for (int r = 1; r < size; ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
    all.resize(offsets.back() + counts.back());
  }
  MPI_Gatherv(edges.data(), count, MPI_INT, all.data(), counts.data(), offsets.data(), MPI_INT, 0, comm);
  std::string failed;
  if (rank == 0) {
    try {
      std::vector<PairIndex> pattern;
      pattern.reserve(all.size() / 2);
      for (std::size_t k = 0; k + 1 < all.size(); k += 2) pattern.emplace_back(all[k], all[k + 1]);
      const std::vector<int> position = nested_dissection(static_cast<int>(rows / 3), pattern);
      perm.resize(rows);  // PERM_IN(i): the (1-based) step at which unknown i is eliminated
      for (PetscInt i = 0; i < rows; ++i) perm[i] = 3 * position[i / 3] + i % 3 + 1;
    } catch (const std::exception& e) {
      failed = e.what();
    }
  }
  int ok = failed.empty() ? 1 : 0;
  MPI_Bcast(&ok, 1, MPI_INT, 0, comm);
  if (!ok) return failed.empty() ? "the nested-dissection ordering failed on the host rank" : failed;
  return "";
}

std::string MumpsCholesky::State::analyse(Mat A) {
  read_entries(A, true);
  PetscInt rows, cols;
  THICKEN_PETSC_CALL(MatGetSize(A, &rows, &cols));
  if (mumps_ordering == 0) {
    const std::string failed = order_on_host(rows);
    if (!failed.empty()) return failed;
  }
  id.n = static_cast<MUMPS_INT>(rows);
  icntl(id, 18) = 3;  // distributed assembled matrix
  icntl(id, 7) = mumps_ordering == 0 ? 1 : mumps_ordering;  // 1: the ordering in PERM_IN
  icntl(id, 28) = 1;  // sequential analysis (on the host)
  id.nnz_loc = static_cast<MUMPS_INT8>(irn.size());
  id.irn_loc = irn.data();
  id.jcn_loc = jcn.data();
  id.a_loc = a.data();
  id.perm_in = rank == 0 && mumps_ordering == 0 ? perm.data() : nullptr;
  call(kAnalyse);
  if (infog(id, 1) < 0) return mumps_error("analysis", id);

  VecScatterDestroy(&scatter);
  VecDestroy(&host);
  Vec v;
  THICKEN_PETSC_CALL(MatCreateVecs(A, nullptr, &v));
  THICKEN_PETSC_CALL(VecScatterCreateToZero(v, &scatter, &host));
  VecDestroy(&v);
  analysed = true;
  return "";
}

std::string MumpsCholesky::State::factorise() {
  id.a_loc = a.data();
  for (int attempt = 0;; ++attempt) {
    call(kFactorise);
    if (infog(id, 1) >= 0 || !workspace_error(infog(id, 1)) || attempt == 4) break;
    // MUMPS underestimated its workspace: more relaxation, kept for the factorisations after.
    icntl(id, 14) = 2 * std::max(icntl(id, 14), 20);
  }
  if (infog(id, 1) < 0) return mumps_error("factorisation", id);
  // SYM = 1 does not pivot and factorises an indefinite matrix without complaint: its negative
  // pivots (INFOG(12), counted at the root too with ICNTL(13) = 1) say it is not R_FU.
  if (infog(id, 12) > 0)
    return "the resistance matrix is not positive definite (" + std::to_string(infog(id, 12)) +
           " negative pivots in MUMPS's factorisation: a NaN or a negative drag)";
  return "";
}

void MumpsCholesky::State::to_host(Vec v, double* column) {
  THICKEN_PETSC_CALL(VecScatterBegin(scatter, v, host, INSERT_VALUES, SCATTER_FORWARD));
  THICKEN_PETSC_CALL(VecScatterEnd(scatter, v, host, INSERT_VALUES, SCATTER_FORWARD));
  if (rank != 0) return;
  const PetscScalar* h;
  THICKEN_PETSC_CALL(VecGetArrayRead(host, &h));
  std::copy(h, h + id.n, column);
  THICKEN_PETSC_CALL(VecRestoreArrayRead(host, &h));
}

void MumpsCholesky::State::from_host(const double* column, Vec v) {
  if (rank == 0) {
    PetscScalar* h;
    THICKEN_PETSC_CALL(VecGetArray(host, &h));
    std::copy(column, column + id.n, h);
    THICKEN_PETSC_CALL(VecRestoreArray(host, &h));
  }
  THICKEN_PETSC_CALL(VecScatterBegin(scatter, host, v, INSERT_VALUES, SCATTER_REVERSE));
  THICKEN_PETSC_CALL(VecScatterEnd(scatter, host, v, INSERT_VALUES, SCATTER_REVERSE));
}

void MumpsCholesky::State::solve_columns(int count) {
  id.nrhs = count;
  id.lrhs = id.n;
  id.rhs = rank == 0 ? columns.data() : nullptr;
  icntl(id, 20) = 0;  // dense right-hand sides on the host
  icntl(id, 21) = 0;  // solutions on the host, in place of the right-hand sides
  call(kSolve);
  if (infog(id, 1) < 0) throw SolveError(mumps_error("solve", id));
}

MumpsCholesky::MumpsCholesky(MPI_Comm comm) : s_(std::make_unique<State>()) {
  MPI_Comm_dup(comm, &s_->comm);
  MPI_Comm_rank(s_->comm, &s_->rank);
  s_->id.comm_fortran = static_cast<MUMPS_INT>(MPI_Comm_c2f(s_->comm));
  s_->id.sym = 1;  // symmetric positive definite: no pivoting
  s_->id.par = 1;  // the host works too
  s_->call(kInit);
  if (infog(s_->id, 1) < 0) throw SolveError(mumps_error("initialisation", s_->id));
  for (int k : {1, 2, 3}) icntl(s_->id, k) = -1;  // no output: failures are reported by thicken
  icntl(s_->id, 4) = 0;
  icntl(s_->id, 13) = 1;  // the root node on one rank, not ScaLAPACK: its pivots are counted too
  try {
    s_->apply_options();
  } catch (...) {  // no destructor runs for a constructor that throws
    s_->call(kEnd);
    MPI_Comm_free(&s_->comm);
    throw;
  }
}

// The -mat_mumps_icntl_<k> and -mat_mumps_cntl_<k> options of PETSc's interface apply here too,
// except those that fix how this interface hands MUMPS the matrix, the right-hand sides and the
// solutions. -mat_mumps_icntl_7 picks one of MUMPS's orderings instead of ours.
void MumpsCholesky::State::apply_options() {
  for (int k = 1; k <= 60; ++k) {
    const std::string name = "-mat_mumps_icntl_" + std::to_string(k);
    PetscInt value;
    PetscBool given = PETSC_FALSE;
    THICKEN_PETSC_CALL(PetscOptionsGetInt(nullptr, nullptr, name.c_str(), &value, &given));
    if (!given) continue;
    if (k == 18 || k == 20 || k == 21 || k == 28)
      throw SolverOptionError("option " + name +
                              " is fixed by thicken's direct MUMPS interface (distributed matrix, "
                              "right-hand sides and solutions on the host, sequential analysis); give "
                              "-pc_factor_mat_solver_type mumps to use PETSc's interface, where it applies");
    if (k == 7) mumps_ordering = value == 1 ? 0 : static_cast<int>(value);  // 1: PERM_IN, ours
    else icntl(id, k) = static_cast<int>(value);
  }
  for (int k = 1; k <= 15; ++k) {
    const std::string name = "-mat_mumps_cntl_" + std::to_string(k);
    PetscReal value;
    PetscBool given = PETSC_FALSE;
    THICKEN_PETSC_CALL(PetscOptionsGetReal(nullptr, nullptr, name.c_str(), &value, &given));
    if (given) id.cntl[k - 1] = value;
  }
  if (icntl(id, 4) > 0)
    for (int k : {1, 2, 3}) icntl(id, k) = 6;  // MUMPS's diagnostics to standard output, as PETSc does
}

MumpsCholesky::~MumpsCholesky() {
  s_->call(kEnd);
  VecScatterDestroy(&s_->scatter);
  VecDestroy(&s_->host);
  MPI_Comm_free(&s_->comm);
}

void MumpsCholesky::forget_pattern() { s_->analysed = s_->factored = false; }

std::string MumpsCholesky::factor(Mat A) {
  State& s = *s_;
  s.factored = false;
  s.failure.clear();
  if (!s.analysed || !s.read_entries(A, false)) s.failure = s.analyse(A);
  if (s.failure.empty()) s.failure = s.factorise();
  s.factored = s.failure.empty();
  return s.failure;
}

void MumpsCholesky::solve(Vec b, Vec x) {
  State& s = *s_;
  if (!s.factored) {
    THICKEN_PETSC_CALL(VecSetInf(x));
    return;
  }
  s.columns.resize(s.rank == 0 ? s.id.n : 0);
  s.to_host(b, s.columns.data());
  s.solve_columns(1);
  s.from_host(s.columns.data(), x);
}

void MumpsCholesky::solve(Mat B, Mat X) {
  State& s = *s_;
  PetscInt count;
  THICKEN_PETSC_CALL(MatGetSize(B, nullptr, &count));
  Vec v;
  if (!s.factored) {
    for (PetscInt k = 0; k < count; ++k) {
      THICKEN_PETSC_CALL(MatDenseGetColumnVecWrite(X, k, &v));
      THICKEN_PETSC_CALL(VecSetInf(v));
      THICKEN_PETSC_CALL(MatDenseRestoreColumnVecWrite(X, k, &v));
    }
    return;
  }
  const std::size_t n = s.id.n;
  s.columns.resize(s.rank == 0 ? n * count : 0);
  for (PetscInt k = 0; k < count; ++k) {
    THICKEN_PETSC_CALL(MatDenseGetColumnVecRead(B, k, &v));
    s.to_host(v, s.columns.data() + (s.rank == 0 ? k * n : 0));
    THICKEN_PETSC_CALL(MatDenseRestoreColumnVecRead(B, k, &v));
  }
  s.solve_columns(static_cast<int>(count));
  for (PetscInt k = 0; k < count; ++k) {
    THICKEN_PETSC_CALL(MatDenseGetColumnVecWrite(X, k, &v));
    s.from_host(s.columns.data() + (s.rank == 0 ? k * n : 0), v);
    THICKEN_PETSC_CALL(MatDenseRestoreColumnVecWrite(X, k, &v));
  }
}

const std::string& MumpsCholesky::failure() const { return s_->failure; }
int MumpsCholesky::ordering_used() const { return infog(s_->id, 7); }
double MumpsCholesky::factor_flops() const { return s_->id.rinfog[2]; }

bool mumps_cholesky_available() { return true; }

#else  // built without dmumps_c.h: the MUMPS that PETSc links is reached through PETSc only

struct MumpsCholesky::State {
  std::string failure;
};
namespace {
[[noreturn]] void unavailable() { throw SolveError("this thicken was built without MUMPS's headers (dmumps_c.h)"); }
}  // namespace
MumpsCholesky::MumpsCholesky(MPI_Comm) { unavailable(); }
MumpsCholesky::~MumpsCholesky() = default;
void MumpsCholesky::forget_pattern() {}
std::string MumpsCholesky::factor(Mat) { unavailable(); }
void MumpsCholesky::solve(Vec, Vec) { unavailable(); }
void MumpsCholesky::solve(Mat, Mat) { unavailable(); }
const std::string& MumpsCholesky::failure() const { return s_->failure; }
int MumpsCholesky::ordering_used() const { return 0; }
double MumpsCholesky::factor_flops() const { return 0; }
bool mumps_cholesky_available() { return false; }

#endif

}  // namespace thicken
