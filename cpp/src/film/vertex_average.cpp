#include "sqfilm/film/vertex_average.hpp"

#include <algorithm>
#include <vector>

#include "sqfilm/film/curvature_sizing.hpp"

namespace sqfilm {

void vertex_average(Film& film, const VertexAverageOptions& opt) {
  const HalfedgeMesh& m = film.mesh();
  std::vector<Halfedge> ring;
  const std::vector<double> curv = curvature_sizes(film);
  for (int p = 0; p < opt.passes; ++p) {
    const RowMatX3d N = film.vertex_normals();
    const RowMatX3d& X0 = film.X();  // every vertex of a pass moves from the same positions
    RowMatX3d X = X0;
    // Each face's centroid and weight (its area in units of its target edge squared), once per
    // pass: three vertices share them, and the sizing's distance to the object is the dear part.
    std::vector<Vec3> centroid(static_cast<size_t>(m.n_faces()));
    std::vector<double> weight(static_cast<size_t>(m.n_faces()));
    for (Face fc : m.faces()) {
      const std::array<Vertex, 3> f = m.face_vertices(fc);
      const int i0 = f[0].idx(), i1 = f[1].idx(), i2 = f[2].idx();
      const Vec3 a = X0.row(i0), b = X0.row(i1), c = X0.row(i2);
      const Vec3 cen = (a + b + c) / 3.0;
      const double h = std::min({film.sizing().at(cen, film.object()), curv[i0], curv[i1], curv[i2]});
      centroid[fc.idx()] = cen;
      weight[fc.idx()] = 0.5 * (b - a).cross(c - a).norm() / (h * h);
    }
    for (Vertex v : m.vertices()) {
      const Vec3 x = X0.row(v.idx()).transpose();
      m.outgoing(v, ring);
      if (film.tag(v) == VertexTag::Interior) {
        Vec3 acc = Vec3::Zero();
        double wsum = 0.0;
        for (Halfedge g : ring) {
          if (m.is_boundary(g)) continue;
          const int k = m.face(g).idx();
          acc += weight[k] * centroid[k];
          wsum += weight[k];
        }
        if (wsum <= 0) continue;
        const Vec3 n = N.row(v.idx()).transpose();
        Vec3 d = acc / wsum - x;
        d -= d.dot(n) * n;
        X.row(v.idx()) = (x + opt.relax * d).transpose();
      } else {
        const Halfedge hb = m.halfedge(v);
        const Vec3 xn = X0.row(m.head(hb).idx()), xp = X0.row(m.tail(m.prev(hb)).idx());
        const Vec3 tdir = (xn - xp).normalized();
        const Vec3 d = tdir.dot(0.5 * (xn + xp) - x) * tdir;
        X.row(v.idx()) = film.project(v, x + opt.relax * d).transpose();
      }
    }
    film.set_positions(X);
  }
}

}  // namespace sqfilm
