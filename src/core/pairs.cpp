#include "thicken/pairs.hpp"
#include <algorithm>
#include <cmath>

namespace thicken {

namespace {

bool within(const Box& box, const Vec2& ri, const Vec2& rj, double reach) {
  return box.separation(ri, rj).d.squaredNorm() < reach * reach;
}

}  // namespace

std::vector<PairIndex> find_pairs_brute_force(const Box& box, const std::vector<Vec2>& pos,
                                              const std::vector<double>& radius, double range) {
  std::vector<PairIndex> pairs;
  const int n = static_cast<int>(pos.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (within(box, pos[i], pos[j], radius[i] + radius[j] + range)) pairs.emplace_back(i, j);
  return pairs;
}

std::vector<PairIndex> find_pairs(const Box& box, const std::vector<Vec2>& pos,
                                  const std::vector<double>& radius, double range) {
  const int n = static_cast<int>(pos.size());
  if (n == 0) return {};
  const double a_max = *std::max_element(radius.begin(), radius.end());
  const double rc = 2 * a_max + range;  // no pair reaches beyond one cell
  const int ncx = std::max(1, static_cast<int>(box.Lx / rc));
  const int ncy = std::max(1, static_cast<int>(box.Ly / rc));
  const double cw = box.Lx / ncx, ch = box.Ly / ncy;

  // Particles are wrapped copies, so cell indices are always in range.
  std::vector<int> cell_start(ncx * ncy + 1, 0), cell_of(n), sorted(n);
  std::vector<Vec2> wrapped(pos);
  for (int i = 0; i < n; ++i) {
    box.wrap(wrapped[i]);
    const int cx = std::min(ncx - 1, static_cast<int>(wrapped[i].x() / cw));
    const int cy = std::min(ncy - 1, static_cast<int>(wrapped[i].y() / ch));
    cell_of[i] = cy * ncx + cx;
    ++cell_start[cell_of[i] + 1];
  }
  for (int c = 0; c < ncx * ncy; ++c) cell_start[c + 1] += cell_start[c];
  {
    std::vector<int> fill(cell_start.begin(), cell_start.end() - 1);
    for (int i = 0; i < n; ++i) sorted[fill[cell_of[i]]++] = i;
  }

  std::vector<PairIndex> pairs;
  std::vector<int> candidates;
  const double dx_le = box.offset();
  for (int i = 0; i < n; ++i) {
    candidates.clear();
    const int cy = cell_of[i] / ncx;
    for (int dy = -1; dy <= 1; ++dy) {
      int row = cy + dy;
      // Across the top boundary the row above is row 0 seen through the image shifted by
      // +Δx, so its particles near x_i sit at x_i − Δx; across the bottom, at x_i + Δx.
      double shift = 0;
      if (row >= ncy) { row -= ncy; shift = dx_le; }
      if (row < 0) { row += ncy; shift = -dx_le; }
      const double x = wrapped[i].x() - shift;
      const int lo = static_cast<int>(std::floor((x - rc) / cw));
      const int hi = static_cast<int>(std::floor((x + rc) / cw));
      const int span = std::min(hi - lo + 1, ncx);
      for (int k = 0; k < span; ++k) {
        const int col = ((lo + k) % ncx + ncx) % ncx;
        const int c = row * ncx + col;
        for (int s = cell_start[c]; s < cell_start[c + 1]; ++s)
          if (sorted[s] > i) candidates.push_back(sorted[s]);
      }
    }
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    for (int j : candidates)
      if (within(box, wrapped[i], wrapped[j], radius[i] + radius[j] + range))
        pairs.emplace_back(i, j);
  }
  return pairs;
}

}  // namespace thicken
