#include "fan_breaks.hpp"

#include <algorithm>
#include <cmath>

namespace sqfilm::detail {

int fan_breaks(const SuperQuadric& sq, const Vec3& q0, const Vec3& dq, double* breaks) {
  int nb = 0;
  breaks[nb++] = 0.0;
  breaks[nb++] = 1.0;
  const bool same = sq.lam_h() == sq.lam_v();
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) {
      if (!same && j == 2) continue;
      for (double s : {1.0, -1.0}) {
        const double den = dq[i] - s * dq[j];
        if (std::abs(den) < 1e-300) continue;
        const double t = (s * q0[j] - q0[i]) / den;
        if (t > 1e-12 && t < 1.0 - 1e-12) breaks[nb++] = t;
      }
    }
  // |q_i|^lam is smooth at q_i = 0 only for even integer lam: for any other exponent the
  // coordinate planes are breaks too (the integrand's derivatives of order > lam jump there).
  for (int i = 0; i < 3; ++i) {
    const double e = i < 2 ? sq.lam_h() : sq.lam_v();
    if (e == std::floor(e) && std::fmod(e, 2.0) == 0.0) continue;
    if (std::abs(dq[i]) < 1e-300) continue;
    const double t = -q0[i] / dq[i];
    if (t > 1e-12 && t < 1.0 - 1e-12) breaks[nb++] = t;
  }
  if (!same) {
    // Roots of H(q(t)) - |q3(t)| on a sample of the path, each refined by bisection.
    const double lh = sq.lam_h();
    auto f = [&](double t) {
      const Vec3 qq = q0 + t * dq;
      const double u = std::abs(qq[0]), v = std::abs(qq[1]), m = std::max(u, v);
      const double H = m == 0.0 ? 0.0 : m * std::pow(std::pow(u / m, lh) + std::pow(v / m, lh), 1.0 / lh);
      return H - std::abs(qq[2]);
    };
    const int ns = 32;
    double t0 = 0.0, f0 = f(0.0);
    for (int k = 1; k <= ns && nb < kMaxFanBreaks - 2; ++k) {
      const double t1 = static_cast<double>(k) / ns, f1 = f(t1);
      if ((f0 < 0.0) != (f1 < 0.0)) {
        double lo = t0, hi = t1;
        const bool neg_lo = f0 < 0.0;
        for (int it = 0; it < 50; ++it) {
          const double mid = 0.5 * (lo + hi);
          ((f(mid) < 0.0) == neg_lo ? lo : hi) = mid;
        }
        const double t = 0.5 * (lo + hi);
        if (t > 1e-12 && t < 1.0 - 1e-12) breaks[nb++] = t;
      }
      t0 = t1;
      f0 = f1;
    }
  }
  std::sort(breaks, breaks + nb);
  return nb;
}

}  // namespace sqfilm::detail
