#include "sqfilm/film/neck.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>
#include <utility>

namespace sqfilm {

namespace {

// Graph distance along the edges from the source vertices (infinity where out of reach).
std::vector<double> edge_distance(const RowMatX3d& X, const RowMatX3i& F, const std::vector<int>& sources) {
  const int n = static_cast<int>(X.rows());
  std::vector<int> start(static_cast<size_t>(n) + 1, 0);
  for (Eigen::Index k = 0; k < F.rows(); ++k)
    for (int j = 0; j < 3; ++j) {
      const int v = F(k, j);
      if (v < 0 || v >= n) throw Error("narrowest_neck: a face index is out of range");
      start[v + 1] += 2;
    }
  for (int v = 0; v < n; ++v) start[v + 1] += start[v];
  std::vector<int> fill(start.begin(), start.end() - 1), nbr(static_cast<size_t>(start[n]));
  for (Eigen::Index k = 0; k < F.rows(); ++k)
    for (int j = 0; j < 3; ++j) {
      const int v = F(k, j);
      nbr[fill[v]++] = F(k, (j + 1) % 3);
      nbr[fill[v]++] = F(k, (j + 2) % 3);
    }
  std::vector<double> d(n, std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (int s : sources) {
    if (s < 0 || s >= n) throw Error("narrowest_neck: a loop vertex is out of range");
    d[s] = 0.0;
    queue.emplace(0.0, s);
  }
  while (!queue.empty()) {
    const auto [dv, v] = queue.top();
    queue.pop();
    if (dv > d[v]) continue;
    for (int p = start[v]; p < start[v + 1]; ++p) {
      const int w = nbr[p];
      const double dw = dv + (X.row(w) - X.row(v)).norm();
      if (dw < d[w]) {
        d[w] = dw;
        queue.emplace(dw, w);
      }
    }
  }
  return d;
}

// Distances within `tol` of the smallest of a run are one level (a run starts at the smallest
// value not yet taken): two vertices that rounding put 1e-16 apart would otherwise make a piece
// of that width and a slope of 1e16 in it.
void merge_close_levels(std::vector<double>& d, double tol) {
  std::vector<int> order;
  for (int v = 0; v < static_cast<int>(d.size()); ++v)
    if (std::isfinite(d[v])) order.push_back(v);
  std::sort(order.begin(), order.end(), [&](int p, int q) { return d[p] < d[q]; });
  double first = -std::numeric_limits<double>::infinity();
  for (int v : order) {
    if (d[v] > first + tol) first = d[v];
    d[v] = first;
  }
}

// A sum that keeps what rounding drops (Neumaier): slopes of up to ~1/tol enter and leave the
// running slope of the level curve's length, which must come back to the small ones to their own
// rounding, not to that of the large ones.
struct CompensatedSum {
  double sum = 0.0, carry = 0.0;
  void add(double x) {
    const double t = sum + x;
    carry += std::abs(sum) >= std::abs(x) ? (sum - t) + x : (x - t) + sum;
    sum = t;
  }
  double value() const { return sum + carry; }
};

// Where a face's piece of the level curve's length begins or ends: its slope changes by dslope
// and, where two of its distances are equal, the length jumps by jump.
struct Event {
  double level, dslope, jump;
};

}  // namespace

Neck narrowest_neck(const RowMatX3d& X, const RowMatX3i& F, const std::vector<int>& loop,
                    const std::vector<int>& others) {
  Neck neck;
  if (loop.empty()) return neck;
  std::vector<double> d = edge_distance(X, F, loop);
  double farthest = 0.0;
  for (double x : d)
    if (std::isfinite(x)) farthest = std::max(farthest, x);
  merge_close_levels(d, 1e-9 * farthest);
  double top = farthest;  // the levels measured: (0, top]
  if (!others.empty()) {
    top = std::numeric_limits<double>::infinity();
    for (int v : others) {
      if (v < 0 || v >= static_cast<int>(d.size())) throw Error("narrowest_neck: a boundary vertex is out of range");
      top = std::min(top, d[v]);
    }
  }
  if (!(top > 0.0)) return neck;

  // In a face with distances a <= b <= c at corners pa, pb, pc the level curve's segment joins
  // edge ab (or bc) to edge ac; it is l_b long at s = b and grows linearly from 0 at a to l_b,
  // then shrinks linearly to 0 at c.
  std::vector<Event> events;
  events.reserve(static_cast<size_t>(3 * F.rows()));
  for (Eigen::Index k = 0; k < F.rows(); ++k) {
    int i[3] = {F(k, 0), F(k, 1), F(k, 2)};
    if (!std::isfinite(d[i[0]]) || !std::isfinite(d[i[1]]) || !std::isfinite(d[i[2]])) continue;
    std::sort(i, i + 3, [&](int p, int q) { return d[p] < d[q]; });
    const double a = d[i[0]], b = d[i[1]], c = d[i[2]];
    if (!(c > a)) continue;
    const Vec3 pa = X.row(i[0]), pb = X.row(i[1]), pc = X.row(i[2]);
    const double lb = (pb - (pa + ((b - a) / (c - a)) * (pc - pa))).norm();
    if (b > a) {
      const double k1 = lb / (b - a);
      events.push_back({a, k1, 0.0});
      events.push_back({b, -k1, c > b ? 0.0 : -lb});
    } else {
      events.push_back({a, 0.0, lb});
    }
    if (c > b) {
      const double k2 = lb / (c - b);
      events.push_back({b, -k2, 0.0});
      events.push_back({c, k2, 0.0});
    }
  }
  std::sort(events.begin(), events.end(), [](const Event& p, const Event& q) { return p.level < q.level; });
  // The sweep: the length just below each level (its value before the level's jumps), just
  // above it (after them), and linear in between.
  CompensatedSum slope;
  double length = 0.0;
  const auto consider = [&](double value, double level) {
    if (value < neck.length) {
      neck.length = value;
      neck.level = level;
    }
  };
  for (size_t e = 0; e < events.size();) {
    const double s = events[e].level;
    if (s > top) break;
    if (s > 0.0) consider(length, s);
    for (; e < events.size() && events[e].level == s; ++e) {
      slope.add(events[e].dslope);
      length += events[e].jump;
    }
    if (e == events.size() || s >= top) break;
    consider(length, s);
    length += slope.value() * (events[e].level - s);
  }
  return neck;
}

Neck narrowest_neck(const Film& film) {
  if (!film.attached()) return Neck{};
  return narrowest_neck(film.X(), film.faces(), film.object_loop(), film.wall_loop());
}

}  // namespace sqfilm
