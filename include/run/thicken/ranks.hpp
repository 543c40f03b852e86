// The decisions all ranks of PETSC_COMM_WORLD take together in a run.
#pragma once
#include <functional>
#include <string>

namespace thicken {

bool is_root();
int world_rank_count();
// Runs fn on rank 0 only (file output, locks); an exception there is raised on every rank
// with the same message (a RunFileError as a RunFileError), so that all ranks stop together
// instead of waiting for rank 0.
void on_root(const std::function<void()>& fn);
// The largest of v over the ranks (v itself on one rank).
int max_over_ranks(int v);
// `text` of rank `from`, on every rank.
std::string broadcast_text(std::string text, int from);
// The text of the lowest rank that has one, on every rank ("" if none has).
std::string first_message(const std::string& mine);

}  // namespace thicken
