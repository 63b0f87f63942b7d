// Kernel timings of the sqfilm core (single thread, steady_clock, best of several repeats).
//
// For the sphere and the flat lam = 10 cube at z0 = 4.5 (attached film, equilibrated once so that
// the contact loop has its real shape) and several edge lengths near the object:
//   area        film_area without gradient                         (ns / face)
//   area+grad   film_area with gradient                            (ns / face)  target <= 50
//   vol+grad    film_column_volume with gradient                   (ns / face)
//   hess        triangle_area_hessian + triangle_column_volume_hessian per face, the
//               per-face work of the Newton assembly (ns / face)
//   forces      film.forces() = loop_integrals without gradients    (% of one area+grad)
//   loop+grad   loop_integrals with gradients                      (% of one area+grad)
//   evaluate    film.evaluate(true): area + volume + gradients + wall gaps + cone quadrature
//               (ratio to one area+grad)
// Targets: area+grad <= 50 ns/face; forces <= 10 % of one area+grad evaluation.
//
// Usage: bench_kernels [--csv] [--quick] [--lams 2,10] [--edges 0.16,0.08,0.04] [--edge-far 0.4|auto] [--repeats N] [--min-time S]
#include <cstdio>
#include <string>
#include <vector>

#include "bench_common.hpp"

using namespace bench;

namespace {

struct Row {
  std::string shape;
  int lam;
  double edge;
  int faces, vertices, loop;
  double area, area_grad, vol_grad, hess, forces, loop_grad, eval_grad, eval_nograd;  // seconds
};

Row measure(int lam, double edge, double edge_far, int repeats, double min_time) {
  Film film = make_case(lam, edge, edge_far);
  SolverOptions opt;
  const SolveReport rep = equilibrate(film, opt);
  if (rep.status != SolveStatus::Converged)
    std::fprintf(stderr, "warning: %s edge %.3g: equilibrium not converged (%s); timing the film anyway\n",
                 shape_name(lam), edge, rep.reason.c_str());
  Row r;
  r.shape = shape_name(lam);
  r.lam = lam;
  r.edge = edge;
  r.faces = static_cast<int>(film.faces().rows());
  r.vertices = film.n_vertices();
  r.loop = static_cast<int>(film.object_loop().size());
  const RowMatX3d& X = film.X();
  const RowMatX3i& F = film.faces();
  RowMatX3d G;
  r.area = best_time([&] { consume(film_area(X, F)); }, repeats, min_time);
  r.area_grad = best_time([&] { consume(film_area(X, F, &G)); consume(G(0, 0)); }, repeats, min_time);
  r.vol_grad = best_time([&] { consume(film_column_volume(X, F, &G)); consume(G(0, 0)); }, repeats, min_time);
  r.hess = best_time(
      [&] {
        double s = 0.0;
        for (Eigen::Index k = 0; k < F.rows(); ++k) {
          const Vec3 a = X.row(F(k, 0)), b = X.row(F(k, 1)), c = X.row(F(k, 2));
          const Mat9 H = triangle_area_hessian(a, b, c) - 0.01 * triangle_column_volume_hessian(a, b, c);
          s += H(0, 0) + H(8, 8);
        }
        consume(s);
      },
      repeats, min_time);
  r.forces = best_time([&] { consume(film.forces().Fn.z()); }, repeats, min_time);
  r.loop_grad = best_time([&] { consume(film.loop_integrals(true).cone_volume_lower); }, repeats, min_time);
  r.eval_grad = best_time([&] { consume(film.evaluate(true).volume); }, repeats, min_time);
  r.eval_nograd = best_time([&] { consume(film.evaluate(false).volume); }, repeats, min_time);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const Args args{argc, argv};
  if (args.has("--help") || args.has("-h")) {
    std::printf("usage: bench_kernels [--csv] [--quick] [--lams 2,10] [--edges 0.16,0.08,0.04] [--edge-far 0.4|auto] [--repeats N] [--min-time S]\n");
    return 0;
  }
  const bool csv = args.has("--csv");
  const bool quick = args.has("--quick");
  const std::vector<double> edges = args.list("--edges", quick ? std::vector<double>{0.16, 0.08}
                                                               : std::vector<double>{0.16, 0.08, 0.04});
  const int repeats = args.integer("--repeats", quick ? 3 : 7);
  const double min_time = args.value("--min-time") ? std::atof(args.value("--min-time")) : (quick ? 0.005 : 0.02);

  std::vector<Row> rows;
  for (double lamd : args.list("--lams", {2, 10})) {
    const int lam = static_cast<int>(lamd);
    for (double e : edges) rows.push_back(measure(lam, e, args.edge_far(), repeats, min_time));
  }

  if (csv) {
    std::printf("shape,lam,edge,faces,vertices,loop_vertices,kernel,seconds,ns_per_face,ns_per_loop_vertex,ratio_to_area_grad\n");
    for (const Row& r : rows) {
      const std::pair<const char*, double> k[] = {
          {"area", r.area},       {"area_grad", r.area_grad}, {"vol_grad", r.vol_grad},
          {"hessian_blocks", r.hess}, {"forces", r.forces},     {"loop_grad", r.loop_grad},
          {"evaluate_grad", r.eval_grad}, {"evaluate_nograd", r.eval_nograd}};
      for (const auto& [name, t] : k)
        std::printf("%s,%d,%.4g,%d,%d,%d,%s,%.6e,%.3f,%.3f,%.5f\n", r.shape.c_str(), r.lam, r.edge, r.faces,
                    r.vertices, r.loop, name, t, 1e9 * t / r.faces, 1e9 * t / r.loop, t / r.area_grad);
    }
    return 0;
  }
  std::printf("sqfilm kernel timings (single thread, best of %d, ns/face unless marked)\n", repeats);
  std::printf("%-7s %5s %6s %5s | %5s %9s %8s %6s | %9s %7s %6s | %9s %7s | %9s %6s\n", "shape", "edge", "faces",
              "loop", "area", "area+grad", "vol+grad", "hess", "forces", "%AG", "ns/lv", "loop+grad", "%AG",
              "evaluate", "xAG");
  for (const Row& r : rows) {
    const double nf = 1e9 / r.faces;
    std::printf("%-7s %5.3g %6d %5d | %5.1f %9.1f %8.1f %6.1f | %7.1fus %6.0f%% %6.0f | %7.1fus %6.0f%% | %7.1fus %6.2f\n",
                r.shape.c_str(), r.edge, r.faces, r.loop, r.area * nf, r.area_grad * nf, r.vol_grad * nf,
                r.hess * nf, 1e6 * r.forces, 100 * r.forces / r.area_grad, 1e9 * r.forces / r.loop,
                1e6 * r.loop_grad, 100 * r.loop_grad / r.area_grad, 1e6 * r.eval_grad, r.eval_grad / r.area_grad);
  }
  std::printf("columns: ns/face for area..hess; forces, loop+grad, evaluate per call; %%AG and xAG relative to one\n"
              "area+grad call on the same film; ns/lv = forces per contact-loop vertex\n");
  std::printf("targets: area+grad <= 50 ns/face; forces <= 10%% of one area+grad\n");
  return 0;
}
