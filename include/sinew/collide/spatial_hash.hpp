// A spatial hash of axis-aligned boxes: the broad phase of the full collision rule.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "sinew/core/config.hpp"
#include "sinew/core/error.hpp"

namespace sinew {

/// Boxes hashed into a table of cubic cells (Teschner et al., "Optimized spatial hashing for
/// collision detection of deformable objects", VMV 2003): each box is listed in every cell it
/// overlaps, in a compressed table (no per-cell allocations). A query visits the boxes listed in
/// the cells a query box overlaps, each box once. Hash collisions only add candidates.
template <class S>
class SpatialHash {
 public:
  using vec3 = Eigen::Matrix<S, 3, 1>;

  /// Builds the table over the boxes [lo[i], hi[i]] with cells of edge `cell` > 0 [m].
  void build(S cell, const std::vector<vec3>& lo, const std::vector<vec3>& hi) {
    detail::require(cell > 0 && std::isfinite(double(cell)), "SpatialHash: the cell size must be positive");
    cell_ = cell;
    std::size_t size = 64;
    while (size < 2 * lo.size()) size *= 2;
    mask_ = size - 1;
    start_.assign(size + 1, 0);
    // count, prefix sum, fill: a counting sort of (cell, box) pairs
    for (std::size_t b = 0; b < lo.size(); ++b) cells(lo[b], hi[b], [&](std::size_t h) { ++start_[h + 1]; });
    for (std::size_t h = 0; h < size; ++h) start_[h + 1] += start_[h];
    items_.resize(start_[size]);
    fill_.assign(start_.begin(), start_.end() - 1);
    for (std::size_t b = 0; b < lo.size(); ++b)
      cells(lo[b], hi[b], [&](std::size_t h) { items_[static_cast<std::size_t>(fill_[h]++)] = static_cast<index>(b); });
    seen_.assign(lo.size(), 0);
    stamp_ = 0;
  }

  /// Calls f(box) once for each box listed in a cell that [lo, hi] overlaps (a superset of the
  /// boxes that overlap it).
  template <class F>
  void query(const vec3& lo, const vec3& hi, F&& f) {
    if (++stamp_ == 0) std::fill(seen_.begin(), seen_.end(), 0u), stamp_ = 1;
    cells(lo, hi, [&](std::size_t h) {
      for (index k = start_[h]; k < start_[h + 1]; ++k) {
        const index b = items_[static_cast<std::size_t>(k)];
        if (seen_[static_cast<std::size_t>(b)] == stamp_) continue;
        seen_[static_cast<std::size_t>(b)] = stamp_;
        f(b);
      }
    });
  }

  S cell() const { return cell_; }

 private:
  /// Calls f(hash) for each cell [lo, hi] overlaps; a box over more than max_cells cells (a
  /// point that moved very far) visits every bucket once instead.
  template <class F>
  void cells(const vec3& lo, const vec3& hi, F&& f) const {
    long a[3], b[3];
    double count = 1;
    for (int d = 0; d < 3; ++d) {
      a[d] = static_cast<long>(std::floor(double(lo(d) / cell_)));
      b[d] = static_cast<long>(std::floor(double(hi(d) / cell_)));
      count *= double(b[d] - a[d] + 1);
    }
    if (!(count <= double(max_cells))) {
      for (std::size_t h = 0; h <= mask_; ++h) f(h);
      return;
    }
    for (long i = a[0]; i <= b[0]; ++i)
      for (long j = a[1]; j <= b[1]; ++j)
        for (long k = a[2]; k <= b[2]; ++k) f(hash(i, j, k));
  }
  std::size_t hash(long i, long j, long k) const {
    const auto u = static_cast<std::uint64_t>(i) * 73856093u ^ static_cast<std::uint64_t>(j) * 19349663u ^
                   static_cast<std::uint64_t>(k) * 83492791u;
    return static_cast<std::size_t>(u) & mask_;
  }

  static constexpr long max_cells = 4096;
  S cell_ = 1;
  std::size_t mask_ = 0;
  std::vector<index> start_, items_;
  std::vector<index> fill_;  ///< build()'s next free slot per cell, kept for the next build's memory
  std::vector<unsigned> seen_;
  unsigned stamp_ = 0;
};

}  // namespace sinew
