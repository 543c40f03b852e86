#include "thicken/ranks.hpp"
#include "thicken/runfile.hpp"
#include <petscsys.h>

namespace thicken {

bool is_root() {
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  return rank == 0;
}

int world_rank_count() {
  int size = 1;
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  return size;
}

void on_root(const std::function<void()>& fn) {
  // The message travels with its kind: 'o' for a run-file (output) error, 'e' otherwise.
  std::string error;
  if (is_root()) {
    try {
      fn();
    } catch (const RunFileError& e) {
      error = std::string("o") + e.what();
    } catch (const std::exception& e) {
      error = std::string("e") + (*e.what() ? e.what() : "unknown error");
    }
  }
  error = broadcast_text(error, 0);
  if (error.empty()) return;
  if (error[0] == 'o') throw RunFileError(error.substr(1));
  throw std::runtime_error(error.substr(1));
}

int max_over_ranks(int v) {
  int size = 1;
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  if (size > 1) MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT, MPI_MAX, PETSC_COMM_WORLD);
  return v;
}

std::string broadcast_text(std::string text, int from) {
  int length = static_cast<int>(text.size());
  MPI_Bcast(&length, 1, MPI_INT, from, PETSC_COMM_WORLD);
  text.resize(length);
  if (length > 0) MPI_Bcast(text.data(), length, MPI_CHAR, from, PETSC_COMM_WORLD);
  return text;
}

std::string first_message(const std::string& mine) {
  int rank = 0, size = 1;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  int from = mine.empty() ? size : rank;
  MPI_Allreduce(MPI_IN_PLACE, &from, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD);
  return from == size ? "" : broadcast_text(mine, from);
}

}  // namespace thicken
