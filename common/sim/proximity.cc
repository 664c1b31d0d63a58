#include "common/sim/proximity.h"

#include <algorithm>
#include <limits>

#include "common/error.h"

namespace skysep::sim {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// A query's reach widened past the rounding of x +- r, so the cells it scans hold every
// aircraft the exact test (d < r) can accept; the test itself stays exact.
inline double Widen(double r) { return r * (1 + 1e-12) + 1e-6; }

// Keeps the k best (distance, index) pairs, ascending; ties go to the lower index.
struct Best {
  int k;
  int* j;
  double* d;
  void Reset() {
    for (int s = 0; s < k; ++s) {
      j[s] = -1;
      d[s] = kInf;
    }
  }
  static bool Before(double da, int ja, double db, int jb) {
    return da < db || (da == db && ja >= 0 && (jb < 0 || ja < jb));
  }
  void Offer(int cand, double dist) {
    if (!Before(dist, cand, d[k - 1], j[k - 1])) return;
    int s = k - 1;
    while (s > 0 && Before(dist, cand, d[s - 1], j[s - 1])) {
      d[s] = d[s - 1];
      j[s] = j[s - 1];
      --s;
    }
    d[s] = dist;
    j[s] = cand;
  }
};
}  // namespace

void Proximity::Build(const Eigen::ArrayXd& x, const Eigen::ArrayXd& y, Mode mode) {
  SKYSEP_CHECK(x.size() == y.size(), "Proximity::Build: x and y differ in length");
  n_ = static_cast<int>(x.size());
  x_.assign(x.data(), x.data() + n_);
  y_.assign(y.data(), y.data() + n_);
  grid_ = mode == Mode::kGrid || (mode == Mode::kAuto && n_ >= kGridMinAircraft);
  double x1 = 0, y1 = 0;
  // A non-finite position (a diverged scene) has no cell: answer it the all-pairs way.
  if (grid_ && !(x.allFinite() && y.allFinite())) grid_ = false;
  if (grid_ && n_ > 0) {
    x0_ = x.minCoeff();
    y0_ = y.minCoeff();
    x1 = x.maxCoeff();
    y1 = y.maxCoeff();
  }
  if (!grid_) {
    dist_.resize(n_, n_);
    for (int j = 0; j < n_; ++j) {
      dist_(j, j) = 0.0;
      for (int i = j + 1; i < n_; ++i) {
        const double dx = x_[i] - x_[j];
        const double dy = y_[i] - y_[j];
        const double d = std::sqrt(dx * dx + dy * dy);
        dist_(i, j) = d;
        dist_(j, i) = d;
      }
    }
    return;
  }
  // About four cells per aircraft (a query's box then covers few aircraft beyond its own
  // reach), and never more than ~12N cells: w / h and hh / h are at most 2N.
  const double w = x1 - x0_, hh = y1 - y0_;
  const double nd = std::max(n_, 1);
  h_ = std::max({0.5 * std::sqrt(w * hh / nd), 0.5 * std::max(w, hh) / nd, 1.0});
  cols_ = static_cast<int>(w / h_) + 1;
  rows_ = static_cast<int>(hh / h_) + 1;
  const size_t cells = static_cast<size_t>(cols_) * static_cast<size_t>(rows_);
  cell_start_.assign(cells + 1, 0);
  cell_of_.resize(static_cast<size_t>(n_));
  for (int i = 0; i < n_; ++i) {
    const int c = Column(x_[i]) + Row(y_[i]) * cols_;
    cell_of_[static_cast<size_t>(i)] = c;
    ++cell_start_[static_cast<size_t>(c) + 1];
  }
  for (size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  order_.resize(static_cast<size_t>(n_));
  fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (int i = 0; i < n_; ++i) {
    int& slot = fill_[static_cast<size_t>(cell_of_[static_cast<size_t>(i)])];
    order_[static_cast<size_t>(slot++)] = i;
  }
}

int Proximity::Column(double x) const {
  const double v = (x - x0_) / h_;
  if (!(v > 0)) return 0;
  if (v >= cols_ - 1) return cols_ - 1;
  return static_cast<int>(v);
}

int Proximity::Row(double y) const {
  const double v = (y - y0_) / h_;
  if (!(v > 0)) return 0;
  if (v >= rows_ - 1) return rows_ - 1;
  return static_cast<int>(v);
}

template <class F>
void Proximity::ForCandidates(double x, double y, double r, F&& f) const {
  const double rw = Widen(r);
  const int c0 = Column(x - rw), c1 = Column(x + rw);
  const int r0 = Row(y - rw), r1 = Row(y + rw);
  for (int row = r0; row <= r1; ++row) {
    // A row's cells are contiguous in order_.
    const int end = cell_start_[static_cast<size_t>(c1 + 1 + row * cols_)];
    for (int p = cell_start_[static_cast<size_t>(c0 + row * cols_)]; p < end; ++p)
      f(order_[static_cast<size_t>(p)]);
  }
}

void Proximity::Within(int i, double radius, std::vector<int>* out) const {
  out->clear();
  if (!grid_) {
    const double* col = dist_.col(i).data();
    for (int j = 0; j < n_; ++j)
      if (j != i && col[j] < radius) out->push_back(j);
    return;
  }
  ForCandidates(x_[i], y_[i], radius, [&](int j) {
    if (j != i && Distance(i, j) < radius) out->push_back(j);
  });
  std::sort(out->begin(), out->end());
}

int Proximity::CountWithinGrid(int i, double radius) const {
  int count = 0;
  ForCandidates(x_[i], y_[i], radius, [&](int j) { count += (j != i) & (Distance(i, j) < radius); });
  return count;
}

void Proximity::NearestGeneral(int i, int k, int* out, double* dist) const {
  SKYSEP_CHECK(k >= 1, "Proximity::Nearest: k must be at least 1");
  double local[16];
  std::vector<double> heap;
  double* d = dist;
  if (d == nullptr) {
    if (k > 16) heap.resize(static_cast<size_t>(k));
    d = k > 16 ? heap.data() : local;
  }
  Best best{k, out, d};
  best.Reset();
  if (!grid_) {
    const double* col = dist_.col(i).data();
    for (int j = 0; j < n_; ++j)
      if (j != i) best.Offer(j, col[j]);
    return;
  }
  // The cells of a box around i, grown until its k-th best is nearer than the box's half-side
  // (every aircraft outside the scanned cells is farther than that) or the box covers the grid.
  // First half-side: 1.5x the k-th neighbour's expected distance at the density of the 9 x 9
  // cells around i (the grid's mean density when they hold fewer than 3 others): scenes spread
  // unevenly as aircraft fly to their targets.
  const double xi = x_[i], yi = y_[i];
  const int cell = cell_of_[static_cast<size_t>(i)];
  const int cx = cell % cols_, cy = cell / cols_;
  int around = -1;  // aircraft in the 9 x 9 block (clipped to the grid), i excluded
  const int c0 = std::max(cx - 4, 0), c1 = std::min(cx + 4, cols_ - 1);
  const int r0 = std::max(cy - 4, 0), r1 = std::min(cy + 4, rows_ - 1);
  for (int row = r0; row <= r1; ++row)
    around += cell_start_[static_cast<size_t>(c1 + 1 + row * cols_)] -
              cell_start_[static_cast<size_t>(c0 + row * cols_)];
  const double block_cells = static_cast<double>(c1 - c0 + 1) * (r1 - r0 + 1);
  const double area_per_aircraft = around >= 3 ? block_cells * h_ * h_ / around
                                               : static_cast<double>(cols_) * rows_ * h_ * h_ / n_;
  double rho = 1.5 * std::sqrt(k / M_PI * area_per_aircraft);
  for (;;) {
    best.Reset();
    // A candidate whose squared distance exceeds the k-th best's by more than sqrt's rounding
    // can neither beat nor tie it: skip its sqrt.
    double cut2 = kInf;
    ForCandidates(xi, yi, rho, [&](int j) {
      const double dx = xi - x_[j], dy = yi - y_[j];
      const double d2 = dx * dx + dy * dy;
      if (j == i || d2 > cut2) return;
      best.Offer(j, std::sqrt(d2));
      cut2 = d[k - 1] * d[k - 1] * (1 + 1e-15);
    });
    if (out[k - 1] >= 0 && d[k - 1] < rho) return;
    const double rw = Widen(rho);
    if (Column(xi - rw) == 0 && Column(xi + rw) == cols_ - 1 && Row(yi - rw) == 0 &&
        Row(yi + rw) == rows_ - 1)
      return;  // every aircraft was a candidate
    rho *= 2;
  }
}

void Proximity::PairsWithin(double radius, std::vector<uint64_t>* out, double* min_distance) const {
  out->clear();
  if (!grid_) {
    double min_d = kInf;
    for (int i = 0; i < n_; ++i) {
      const double* col = dist_.col(i).data();
      for (int j = i + 1; j < n_; ++j) {
        const double d = col[j];
        min_d = std::min(min_d, d);
        if (d < radius) out->push_back((static_cast<uint64_t>(i) << 32) | static_cast<uint32_t>(j));
      }
    }
    if (min_distance != nullptr) *min_distance = min_d;
    return;
  }
  std::vector<int> near;
  double min_d = kInf;  // over the pairs found: the global minimum when any is found
  for (int i = 0; i < n_; ++i) {
    near.clear();
    ForCandidates(x_[i], y_[i], radius, [&](int j) {
      if (j <= i) return;
      const double d = Distance(i, j);
      if (d < radius) {
        near.push_back(j);
        min_d = std::min(min_d, d);
      }
    });
    std::sort(near.begin(), near.end());
    for (int j : near) out->push_back((static_cast<uint64_t>(i) << 32) | static_cast<uint32_t>(j));
  }
  if (min_distance != nullptr) *min_distance = out->empty() ? MinDistance() : min_d;
}

double Proximity::MinDistance() const {
  double min_d = kInf;
  if (!grid_) {
    for (int i = 1; i < n_; ++i) {
      const double* col = dist_.col(i).data();
      for (int j = 0; j < i; ++j) min_d = std::min(min_d, col[j]);
    }
    return min_d;
  }
  int j;
  double d;
  for (int i = 0; i < n_; ++i) {
    Nearest(i, 1, &j, &d);
    min_d = std::min(min_d, d);
  }
  return min_d;
}

}  // namespace skysep::sim
