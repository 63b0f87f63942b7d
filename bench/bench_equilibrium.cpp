// Equilibrium timings of the sqfilm core (single thread, steady_clock).
//
// For the sphere and the flat lam = 10 cube at z0 = 4.5 and several edge lengths near the object:
//   cold  make_attached_film at the plane z = 5 + equilibrate (default SolverOptions), best of
//         --cold-repeats builds (mesh build and solve reported separately);
//   warm  from that equilibrium, --warm consecutive steps of: move the object down by 0.005
//         (film.set_object_pose(c - 0.005 e_z, R)) and equilibrate again; mean, median and min
//         per step (the mean is what a fall pays, the min is the noise-free estimate).
// Target: warm re-equilibrium of a ~10k-face film <= 20 ms.  With edge_far = 0.4 the
// default edges 0.16 / 0.08 / 0.04 give 1.3k - 3.3k faces; the extended set (--edges ...,0.02,0.0125)
// reaches ~10k faces (the table prints the face counts).
//
// Usage: bench_equilibrium [--csv] [--quick] [--lams 2,10] [--edges 0.16,0.08,0.04,0.02,0.0125]
//                          [--edge-far 0.4|auto] [--warm 10] [--cold-repeats 3] [--dz 0.005]
#include <cstdio>
#include <string>
#include <vector>

#include "bench_common.hpp"

using namespace bench;

namespace {

struct Row {
  std::string shape;
  int lam;
  double edge, edge_far;
  // cold
  int cold_faces = 0, cold_vertices = 0;
  double build_s = 0, cold_s = 0;  // best build time, best solve time (of the same repeat)
  int cold_iter = 0, cold_evals = 0, cold_sweeps = 0;
  bool cold_ok = false;
  // warm
  int warm_steps = 0, warm_faces = 0, warm_failed = 0;
  double warm_mean_s = 0, warm_median_s = 0, warm_min_s = 0;
  double warm_iter = 0, warm_evals = 0, warm_sweeps = 0;  // means per step
};

Row measure(int lam, double edge, double edge_far, int cold_repeats, int warm_steps, double dz) {
  Row r;
  r.shape = shape_name(lam);
  r.lam = lam;
  r.edge = edge;
  r.edge_far = edge_far_for(edge, edge_far);
  const SolverOptions opt;
  // Warm steps take the production warm path (sqfilm.probe.FilmTracker): equilibrate_at, the
  // predictor from the previous equilibrium and upkeep only when the mesh asks for it.
  const SolverOptions warm_opt;
  Film best = make_case(lam, edge, edge_far);  // placeholder, replaced by the fastest repeat
  double best_total = 1e300;
  for (int k = 0; k < cold_repeats; ++k) {
    const double t0 = now_s();
    Film film = make_case(lam, edge, edge_far);
    const double t1 = now_s();
    const SolveReport rep = equilibrate(film, opt);
    const double t2 = now_s();
    if (t2 - t0 < best_total) {
      best_total = t2 - t0;
      r.build_s = t1 - t0;
      r.cold_s = t2 - t1;
      r.cold_iter = rep.iterations;
      r.cold_evals = rep.gradient_evaluations;
      r.cold_sweeps = rep.sweeps;
      r.cold_ok = rep.status == SolveStatus::Converged;
      r.cold_faces = static_cast<int>(film.faces().rows());
      r.cold_vertices = film.n_vertices();
      best = film;
    }
  }
  if (!r.cold_ok) std::fprintf(stderr, "warning: %s edge %.3g: cold equilibrium not converged\n", r.shape.c_str(), edge);

  std::vector<double> times;
  double it = 0, ev = 0, sw = 0;
  for (int k = 0; k < warm_steps; ++k) {
    const Vec3 c = best.object().centre();
    const Mat3 R = best.object().rotation();
    const double t0 = now_s();
    const SolveReport rep = equilibrate_at(best, c - Vec3(0.0, 0.0, dz), R, warm_opt);
    times.push_back(now_s() - t0);
    it += rep.iterations;
    ev += rep.gradient_evaluations;
    sw += rep.sweeps;
    if (rep.status != SolveStatus::Converged) {
      ++r.warm_failed;
      std::fprintf(stderr, "warning: %s edge %.3g warm step %d: %s\n", r.shape.c_str(), edge, k, rep.reason.c_str());
    }
  }
  r.warm_steps = warm_steps;
  r.warm_faces = static_cast<int>(best.faces().rows());
  if (warm_steps > 0) {
    double sum = 0;
    for (double t : times) sum += t;
    r.warm_mean_s = sum / warm_steps;
    std::vector<double> s = times;
    std::sort(s.begin(), s.end());
    r.warm_min_s = s.front();
    r.warm_median_s = warm_steps % 2 ? s[warm_steps / 2] : 0.5 * (s[warm_steps / 2 - 1] + s[warm_steps / 2]);
    r.warm_iter = it / warm_steps;
    r.warm_evals = ev / warm_steps;
    r.warm_sweeps = sw / warm_steps;
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const Args args{argc, argv};
  if (args.has("--help") || args.has("-h")) {
    std::printf("usage: bench_equilibrium [--csv] [--quick] [--lams 2,10] [--edges 0.16,0.08,0.04,0.02,0.0125] [--edge-far 0.4|auto]\n"
                "                         [--warm 10] [--cold-repeats 3] [--dz 0.005]\n");
    return 0;
  }
  const bool csv = args.has("--csv");
  const bool quick = args.has("--quick");
  const std::vector<double> edges =
      args.list("--edges", quick ? std::vector<double>{0.16, 0.08, 0.04}
                                 : std::vector<double>{0.16, 0.08, 0.04, 0.02, 0.0125});
  const int warm = args.integer("--warm", quick ? 4 : 10);
  const int cold_repeats = args.integer("--cold-repeats", quick ? 1 : 3);
  const double dz = args.value("--dz") ? std::atof(args.value("--dz")) : 0.005;

  std::vector<Row> rows;
  for (double lamd : args.list("--lams", {2, 10})) {
    const int lam = static_cast<int>(lamd);
    for (double e : edges) {
      rows.push_back(measure(lam, e, args.edge_far(), cold_repeats, warm, dz));
      if (args.has("--verbose")) std::fprintf(stderr, "  done %s edge %g\n", shape_name(lam), e);
    }
  }

  if (csv) {
    std::printf("shape,lam,edge,edge_far,faces,vertices,build_ms,cold_ms,cold_iterations,cold_gradient_evaluations,"
                "cold_sweeps,cold_converged,warm_steps,warm_faces,warm_mean_ms,warm_median_ms,warm_min_ms,"
                "warm_iterations,warm_gradient_evaluations,warm_sweeps,warm_failed\n");
    for (const Row& r : rows)
      std::printf("%s,%d,%.4g,%.4g,%d,%d,%.4f,%.4f,%d,%d,%d,%d,%d,%d,%.4f,%.4f,%.4f,%.2f,%.2f,%.2f,%d\n",
                  r.shape.c_str(), r.lam, r.edge, r.edge_far, r.cold_faces, r.cold_vertices, 1e3 * r.build_s,
                  1e3 * r.cold_s, r.cold_iter, r.cold_evals, r.cold_sweeps, r.cold_ok ? 1 : 0, r.warm_steps,
                  r.warm_faces, 1e3 * r.warm_mean_s, 1e3 * r.warm_median_s, 1e3 * r.warm_min_s, r.warm_iter,
                  r.warm_evals, r.warm_sweeps, r.warm_failed);
    return 0;
  }
  std::printf("sqfilm equilibrium timings (single thread; cold = best of %d, warm = %d steps of dz = -%g)\n",
              cold_repeats, warm, dz);
  std::printf("%-7s %6s %6s | %7s %8s %4s %5s %3s | %8s %8s %8s %6s %6s %4s %4s\n", "shape", "edge", "faces",
              "build", "cold", "it", "evals", "ok", "warm", "median", "min", "it", "evals", "swp", "fail");
  for (const Row& r : rows)
    std::printf("%-7s %6.4g %6d | %5.1fms %6.1fms %4d %5d %3s | %6.1fms %6.1fms %6.1fms %6.1f %6.1f %4.1f %4d\n",
                r.shape.c_str(), r.edge, r.cold_faces, 1e3 * r.build_s, 1e3 * r.cold_s, r.cold_iter, r.cold_evals,
                r.cold_ok ? "yes" : "NO", 1e3 * r.warm_mean_s, 1e3 * r.warm_median_s, 1e3 * r.warm_min_s,
                r.warm_iter, r.warm_evals, r.warm_sweeps, r.warm_failed);
  std::printf("target: warm re-equilibrium of a ~10k-face film <= 20 ms\n");
  return 0;
}
