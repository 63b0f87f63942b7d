// Shared helpers of the sqfilm benchmark executables (header only; no target of its own).
//
// The benchmark films: the object (the sphere lam = 2 or the flat lam = 10 cube, r_s = 1) centred
// on the axis at z0 = 4.5 in the tube r_c = 4, h = 10, pierced by the initial attached film at the
// rest plane z = 5, with the volume target V_t = (pi r_c^2 h - V_obj) / 2 and the sizing
// Sizing{edge, edge_far = 0.4, growth = 0.3}.
#pragma once
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "sqfilm/film/initial_mesh.hpp"
#include "sqfilm/solver/minimizer.hpp"

namespace bench {

using namespace sqfilm;

constexpr double kRc = 4.0, kH = 10.0, kRs = 1.0, kZ0 = 4.5, kPlane = 5.0, kEdgeFar = 0.4,
                 kGrowth = 0.3;

inline double target_volume(int lam) {
  return 0.5 * (M_PI * kRc * kRc * kH - SuperQuadric::volume(lam, kRs));
}

// edge_far <= 0 means sqfilm.Config's default, min(0.5, 5 edge).
inline double edge_far_for(double edge, double edge_far) {
  return edge_far > 0 ? edge_far : std::min(0.5, 5.0 * edge);
}

inline Film make_case(int lam, double edge, double edge_far = kEdgeFar, double z0 = kZ0) {
  const Cylinder wall{kRc, kH};
  const SuperQuadric obj(lam, kRs, Vec3(0.0, 0.0, z0), Mat3::Identity());
  return make_attached_film(wall, obj, kPlane, target_volume(lam),
                            Sizing{edge, edge_far_for(edge, edge_far), kGrowth});
}

inline const char* shape_name(int lam) { return lam == 2 ? "sphere" : "cube10"; }

inline double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Keeps results alive so that the optimiser cannot drop the timed calls.
inline volatile double g_sink = 0.0;
inline void consume(double x) { g_sink = g_sink + x; }

// Best-of-`repeats` time of one call of fn (seconds).  Each repeat runs fn `inner` times, with
// `inner` calibrated so that a repeat lasts about `min_repeat` seconds (best of N is the usual
// defence against a shared, noisy machine: interference only ever adds time).
template <class Fn>
double best_time(Fn&& fn, int repeats, double min_repeat) {
  fn();  // warm-up (caches, lazily built quadrature tables, allocations)
  int inner = 1;
  for (;;) {
    const double t0 = now_s();
    for (int i = 0; i < inner; ++i) fn();
    const double dt = now_s() - t0;
    if (dt >= min_repeat || inner >= (1 << 20)) break;
    inner = std::max(inner * 2, static_cast<int>(inner * 1.2 * min_repeat / std::max(dt, 1e-9)));
  }
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const double t0 = now_s();
    for (int i = 0; i < inner; ++i) fn();
    best = std::min(best, (now_s() - t0) / inner);
  }
  return best;
}

// Minimal command line: flags and "--key value" pairs.
struct Args {
  int argc;
  char** argv;
  bool has(const char* flag) const {
    for (int i = 1; i < argc; ++i)
      if (std::strcmp(argv[i], flag) == 0) return true;
    return false;
  }
  const char* value(const char* key) const {
    for (int i = 1; i + 1 < argc; ++i)
      if (std::strcmp(argv[i], key) == 0) return argv[i + 1];
    return nullptr;
  }
  std::vector<double> list(const char* key, std::vector<double> dflt) const {
    const char* v = value(key);
    if (!v) return dflt;
    std::vector<double> out;
    std::string s(v);
    size_t pos = 0;
    while (pos <= s.size()) {
      const size_t comma = s.find(',', pos);
      const std::string tok = s.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
      if (!tok.empty()) out.push_back(std::atof(tok.c_str()));
      if (comma == std::string::npos) break;
      pos = comma + 1;
    }
    return out;
  }
  // --edge-far: a number, or "auto" for Config's min(0.5, 5 edge) (returned as -1).
  double edge_far() const {
    const char* v = value("--edge-far");
    if (!v) return kEdgeFar;
    return std::strcmp(v, "auto") == 0 ? -1.0 : std::atof(v);
  }
  int integer(const char* key, int dflt) const {
    const char* v = value(key);
    return v ? std::atoi(v) : dflt;
  }
};

}  // namespace bench
