// Who is near whom in one scene: the pairwise queries of the reward, the measures, the
// observations and MVP, answered in O(N·k) at scale.
//
// Two modes, one set of answers. With few aircraft (Mode::kAuto below kGridMinAircraft) a
// dense distance matrix serves every query, as cheap as it gets at the paper's N = 20. Beyond
// that a uniform grid over the aircraft's bounding box (about four cells per aircraft) restricts
// each query to the cells it can reach. Both modes compute a distance as
// sqrt(dx * dx + dy * dy) of the same coordinates, so they agree bit for bit: the same
// neighbours, the same order (ascending distance, ties by the lower index), the same values
// (tests/common/sim/proximity_test.cc compares them pair by pair).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace skysep::sim {

class Proximity {
 public:
  enum class Mode { kAuto, kAllPairs, kGrid };
  // kAuto uses the grid from this many aircraft on (docs/benchmarks.md, "Traffic at scale").
  static constexpr int kGridMinAircraft = 64;

  // Indexes the positions (metres), copying them: the queries need nothing else.
  void Build(const Eigen::ArrayXd& x, const Eigen::ArrayXd& y, Mode mode = Mode::kAuto);

  int size() const { return n_; }
  bool uses_grid() const { return grid_; }
  // Distance between aircraft i and j, m (0 for i == j); symmetric.
  double Distance(int i, int j) const {
    if (!grid_) return dist_(i, j);
    const double dx = x_[i] - x_[j], dy = y_[i] - y_[j];
    return std::sqrt(dx * dx + dy * dy);
  }
  // The other aircraft strictly closer than `radius` to i, ascending index, into *out.
  void Within(int i, double radius, std::vector<int>* out) const;
  // How many other aircraft are strictly closer than `radius` to i.
  int CountWithin(int i, double radius) const {
    if (grid_) return CountWithinGrid(i, radius);
    const double* col = dist_.col(i).data();
    int count = 0;
    for (int j = 0; j < n_; ++j) count += (j != i) & (col[j] < radius);
    return count;
  }
  // counts[i] = CountWithin(i, radius) for every aircraft, each pair visited once (the grid
  // scans half of each aircraft's neighbourhood). counts holds size() entries.
  void CountsWithin(double radius, int* counts) const;
  // The up-to-k nearest other aircraft of i, ascending distance (ties: lower index first);
  // -1 pads. `dist`, when given, receives their distances (infinity for padding).
  void Nearest(int i, int k, int* out, double* dist = nullptr) const {
    if (!grid_ && k == 3) {
      NearestThreeDense(i, out, dist);
    } else if (grid_ && k >= 1 && k <= 4) {
      NearestGridFew(i, k, out, dist);
    } else {
      NearestGeneral(i, k, out, dist);
    }
  }
  // The pairs (i < j) strictly closer than `radius`, as i * 2^32 + j, ascending, into *out;
  // with `min_distance`, also MinDistance() (one pass over the pairs without the grid).
  void PairsWithin(double radius, std::vector<uint64_t>* out, double* min_distance = nullptr) const;
  // The smallest pairwise distance (infinity with fewer than 2 aircraft).
  double MinDistance() const;

 private:
  int CountWithinGrid(int i, double radius) const;
  void NearestGeneral(int i, int k, int* out, double* dist) const;
  // The grid's search for k <= 4 (the observations' three, MinDistance's one): every candidate
  // through one compare-and-select network, no data-dependent branch per candidate.
  void NearestGridFew(int i, int k, int* out, double* dist) const;
  template <int K>
  void NearestGridFewK(int i, int* out, double* dist) const;
  // The first half-side of a k-nearest search box around i (NearestGeneral explains it).
  double FirstReach(int i, int k) const;
  // The paper's three neighbours at the paper's N: insertion into a sorted triple. Only the
  // test against the third best branches: it fails for most aircraft once the triple holds
  // near ones, so it predicts well across scenes; the insertion itself is branch-free (values
  // by min/max, exact since b0 <= b1 <= b2; indices by integer masks). Ties keep the lower
  // index (strict comparisons, ascending scan).
  void NearestThreeDense(int i, int* out, double* dist) const {
    const double* col = dist_.col(i).data();
    double b0 = INFINITY, b1 = INFINITY, b2 = INFINITY;
    int i0 = -1, i1 = -1, i2 = -1;
    for (int j = 0; j < n_; ++j) {
      const double dj = j == i ? INFINITY : col[j];
      if (!(dj < b2)) continue;
      const int m0 = -static_cast<int>(dj < b0), m1 = -static_cast<int>(dj < b1);
      i2 = (i1 & m1) | (j & ~m1);
      i1 = (i0 & m0) | (~m0 & ((j & m1) | (i1 & ~m1)));
      i0 = (j & m0) | (i0 & ~m0);
      b2 = std::max(b1, dj);
      b1 = std::max(b0, std::min(b1, dj));
      b0 = std::min(b0, dj);
    }
    out[0] = i0;
    out[1] = i1;
    out[2] = i2;
    if (dist != nullptr) {
      dist[0] = b0;
      dist[1] = b1;
      dist[2] = b2;
    }
  }
  int Column(double x) const {
    const double v = (x - x0_) / h_;
    if (!(v > 0)) return 0;
    if (v >= cols_ - 1) return cols_ - 1;
    return static_cast<int>(v);
  }
  int Row(double y) const {
    const double v = (y - y0_) / h_;
    if (!(v > 0)) return 0;
    if (v >= rows_ - 1) return rows_ - 1;
    return static_cast<int>(v);
  }
  // Calls f(j) for every aircraft in the cells covering [x - r, x + r] x [y - r, y + r].
  template <class F>
  void ForCandidates(double x, double y, double r, F&& f) const;

  int n_ = 0;
  bool grid_ = false;
  std::vector<double> x_, y_;
  Eigen::MatrixXd dist_;  // all-pairs mode: symmetric, zero diagonal
  // Grid mode (about four cells per aircraft): cell (c, r) covers
  // [x0 + c h, x0 + (c + 1) h) x [y0 + r h, ...), the last
  // column and row extended to the box's edge; cell_start_[c + r * cols_] indexes order_, which
  // lists each cell's aircraft in ascending index, and cx_, cy_ their positions in that order
  // (a query's scan reads them in sequence).
  double x0_ = 0, y0_ = 0, h_ = 1;
  int cols_ = 0, rows_ = 0;
  std::vector<int> cell_start_, order_, cell_of_, fill_, sat_;
  std::vector<double> cx_, cy_;
  static constexpr int kRowChunk = 4;
};

}  // namespace skysep::sim
