#include "common/sim/proximity.h"

#include <algorithm>
#include <bit>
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
  // kRowChunk entries of padding: NearestGridFewK reads a row's first kRowChunk blindly.
  order_.resize(static_cast<size_t>(n_ + kRowChunk), -1);
  cx_.assign(static_cast<size_t>(n_ + kRowChunk), 0.0);
  cy_.assign(static_cast<size_t>(n_ + kRowChunk), 0.0);
  for (size_t p = 0; p < static_cast<size_t>(n_); ++p) {
    cx_[p] = x_[static_cast<size_t>(order_[p])];
    cy_[p] = y_[static_cast<size_t>(order_[p])];
  }
  // The 9 x 9 blocks' counts (FirstReach) from a summed-area table: sat_[c + r (cols + 1)] holds
  // the aircraft in the cells left of column c and below row r.
  sat_.assign(static_cast<size_t>(cols_ + 1) * static_cast<size_t>(rows_ + 1), 0);
  for (int r = 0; r < rows_; ++r) {
    int in_row = 0;
    for (int c = 0; c < cols_; ++c) {
      const size_t cell = static_cast<size_t>(c + r * cols_);
      in_row += cell_start_[cell + 1] - cell_start_[cell];
      sat_[static_cast<size_t>(c + 1 + (r + 1) * (cols_ + 1))] =
          sat_[static_cast<size_t>(c + 1 + r * (cols_ + 1))] + in_row;
    }
  }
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
  ForCandidates(x_[i], y_[i], radius,
                [&](int j) { count += (j != i) & (Distance(i, j) < radius); });
  return count;
}

void Proximity::CountsWithin(double radius, int* counts) const {
  std::fill_n(counts, n_, 0);
  if (!grid_) {
    for (int i = 0; i < n_; ++i) counts[i] = CountWithin(i, radius);
    return;
  }
  // Aircraft closer than `radius` lie at most `reach` columns (rows) apart; each pair is met
  // once: from the one earlier in cell order, in its own cell, the cells right of it in its row,
  // and the next `reach` rows.
  const int reach = static_cast<int>(Widen(radius) / h_) + 1;
  const auto pair = [&](int p, int q) {
    const double dx = cx_[static_cast<size_t>(p)] - cx_[static_cast<size_t>(q)];
    const double dy = cy_[static_cast<size_t>(p)] - cy_[static_cast<size_t>(q)];
    const int close = std::sqrt(dx * dx + dy * dy) < radius;
    counts[order_[static_cast<size_t>(p)]] += close;
    counts[order_[static_cast<size_t>(q)]] += close;
  };
  for (int p = 0; p < n_; ++p) {
    const int cell = cell_of_[static_cast<size_t>(order_[static_cast<size_t>(p)])];
    const int c = cell % cols_, r = cell / cols_;
    // The rest of p's cell and the cells right of it in its row: one range.
    const int row_end =
        cell_start_[static_cast<size_t>(std::min(c + reach, cols_ - 1) + 1 + r * cols_)];
    for (int q = p + 1; q < row_end; ++q) pair(p, q);
    const int c0 = std::max(c - reach, 0), c1 = std::min(c + reach, cols_ - 1);
    for (int row = r + 1, r1 = std::min(r + reach, rows_ - 1); row <= r1; ++row) {
      const int end = cell_start_[static_cast<size_t>(c1 + 1 + row * cols_)];
      for (int q = cell_start_[static_cast<size_t>(c0 + row * cols_)]; q < end; ++q) pair(p, q);
    }
  }
}

double Proximity::FirstReach(int i, int k) const {
  // 1.5x the k-th neighbour's expected distance at the density of the 9 x 9 cells around i (the
  // grid's mean density when they hold fewer than 3 others): scenes spread unevenly as aircraft
  // fly to their targets.
  const int cell = cell_of_[static_cast<size_t>(i)];
  const int cx = cell % cols_, cy = cell / cols_;
  const int c0 = std::max(cx - 4, 0), c1 = std::min(cx + 4, cols_ - 1);
  const int r0 = std::max(cy - 4, 0), r1 = std::min(cy + 4, rows_ - 1);
  const auto sat = [&](int c, int r) { return sat_[static_cast<size_t>(c + r * (cols_ + 1))]; };
  // Aircraft in the 9 x 9 block (clipped to the grid), i excluded.
  const int around = sat(c1 + 1, r1 + 1) - sat(c0, r1 + 1) - sat(c1 + 1, r0) + sat(c0, r0) - 1;
  const double block_cells = static_cast<double>(c1 - c0 + 1) * (r1 - r0 + 1);
  const double area_per_aircraft = around >= 3 ? block_cells * h_ * h_ / around
                                               : static_cast<double>(cols_) * rows_ * h_ * h_ / n_;
  return 1.5 * std::sqrt(k / M_PI * area_per_aircraft);
}

template <int K>
void Proximity::NearestGridFewK(int i, int* out, double* dist) const {
  // One box: every candidate's squared distance into a buffer (i itself as NaN: all exponent
  // bits set); the K smallest values by a min/max network (exact, no branch on the data); then
  // only the candidates within sqrt's rounding of the K-th (NearestGeneral's cut) get a sqrt
  // and are ordered by (distance, index), as all pairs order them.
  constexpr int kBuffer = 512;
  double d2[kBuffer + kRowChunk];
  int idx[kBuffer + kRowChunk];
  const double xi = x_[i], yi = y_[i];
  double rho = FirstReach(i, K);
  for (;;) {
    const double rw = Widen(rho);
    const int c0 = Column(xi - rw), c1 = Column(xi + rw);
    const int r0 = Row(yi - rw), r1 = Row(yi + rw);
    int m = 0;
    for (int row = r0; row <= r1; ++row)
      m += cell_start_[static_cast<size_t>(c1 + 1 + row * cols_)] -
           cell_start_[static_cast<size_t>(c0 + row * cols_)];
    if (m > kBuffer) return NearestGeneral(i, K, out, dist);  // a dense cluster: rare
    m = 0;
    const auto take = [&](int p, int at) {
      const double dx = xi - cx_[static_cast<size_t>(p)], dy = yi - cy_[static_cast<size_t>(p)];
      const int j = order_[static_cast<size_t>(p)];
      const uint64_t self = -static_cast<uint64_t>(j == i) & 0x7ff8000000000000ull;
      d2[at] = std::bit_cast<double>(std::bit_cast<uint64_t>(dx * dx + dy * dy) | self);
      idx[at] = j;
    };
    for (int row = r0; row <= r1; ++row) {
      const int begin = cell_start_[static_cast<size_t>(c0 + row * cols_)];
      const int len = cell_start_[static_cast<size_t>(c1 + 1 + row * cols_)] - begin;
      // A row's first kRowChunk always (the arrays' padding makes the reads valid; what is
      // past the row is overwritten next), so a short row costs no mispredicted loop exit.
      for (int q = 0; q < kRowChunk; ++q) take(begin + q, m + q);
      for (int q = kRowChunk; q < len; ++q) take(begin + q, m + q);
      m += len;
    }
    double b[K];
    for (int s = 0; s < K; ++s) b[s] = kInf;
    for (int q = 0; q < m; ++q) {
      const double v = d2[q];  // NaN changes nothing: min(b, NaN) = b
      for (int s = K - 1; s > 0; --s) b[s] = std::max(b[s - 1], std::min(b[s], v));
      b[0] = std::min(b[0], v);
    }
    const double cut = b[K - 1] * (1 + 1e-15);
    int near = 0;  // candidates within the cut, compacted to the front (positions only)
    int sel[kBuffer];
    for (int q = 0; q < m; ++q) {
      sel[near] = q;
      near += d2[q] <= cut;
    }
    // Order them by (distance, index), as all pairs order them. near is K but for ties at the
    // K-th distance or fewer than K others in the box: then by insertion.
    double sd[kBuffer];
    int sj[kBuffer];
    for (int a = 0; a < near; ++a) {
      sd[a] = std::sqrt(d2[sel[a]]);
      sj[a] = idx[sel[a]];
    }
    if (near == K) {
      // Odd-even transposition: K rounds of compare-exchanges of neighbours, branch-free.
      for (int round = 0; round < K; ++round) {
        for (int a = round % 2; a + 1 < K; a += 2) {
          const int swap =
              -static_cast<int>((sd[a + 1] < sd[a]) | ((sd[a + 1] == sd[a]) & (sj[a + 1] < sj[a])));
          const double lo = std::min(sd[a], sd[a + 1]), hi = std::max(sd[a], sd[a + 1]);
          const int ja = (sj[a] & ~swap) | (sj[a + 1] & swap),
                    jb = (sj[a + 1] & ~swap) | (sj[a] & swap);
          sd[a] = lo;
          sd[a + 1] = hi;
          sj[a] = ja;
          sj[a + 1] = jb;
        }
      }
    } else {
      for (int a = 1; a < near; ++a) {
        const double v = sd[a];
        const int j = sj[a];
        int t = a;
        while (t > 0 && (v < sd[t - 1] || (v == sd[t - 1] && j < sj[t - 1]))) {
          sd[t] = sd[t - 1];
          sj[t] = sj[t - 1];
          --t;
        }
        sd[t] = v;
        sj[t] = j;
      }
    }
    if ((near >= K && sd[K - 1] < rho) ||
        (c0 == 0 && c1 == cols_ - 1 && r0 == 0 && r1 == rows_ - 1)) {
      for (int s = 0; s < K; ++s) {
        out[s] = s < near ? sj[s] : -1;
        if (dist != nullptr) dist[s] = s < near ? sd[s] : kInf;
      }
      return;
    }
    rho *= 2;
  }
}

void Proximity::NearestGridFew(int i, int k, int* out, double* dist) const {
  switch (k) {
    case 1:
      return NearestGridFewK<1>(i, out, dist);
    case 2:
      return NearestGridFewK<2>(i, out, dist);
    case 3:
      return NearestGridFewK<3>(i, out, dist);
    default:
      return NearestGridFewK<4>(i, out, dist);
  }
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
  const double xi = x_[i], yi = y_[i];
  double rho = FirstReach(i, k);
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
