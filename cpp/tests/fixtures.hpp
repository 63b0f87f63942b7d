// Procedural test films with element counts known in closed form (the models are pmp-library's
// shapes and geometry-central's test meshes): rings of N vertices around the tube's axis in the
// plane z = 5 of the tube r = 4, h = 10, joined band by band by two triangles per quad, all faces
// counter-clockwise seen from above.
//
//  * disk(N, K): a centre vertex and K rings, the last one on the wall (the free film):
//      V = 1 + N K,  E = N (3K - 1),  F = N (2K - 1),  one boundary loop of N edges,  chi = 1;
//  * annulus(lam, N, K): K rings from the object's cut by the plane (on the object, centred at
//    (0, 0, 5), r_s = 1) to the wall (the attached film):
//      V = N K,  E = N (3K - 2),  F = 2 N (K - 1),  two boundary loops of N edges,  chi = 0.
#pragma once
#include <cmath>
#include <vector>

#include "sqfilm/film/film.hpp"

namespace fixtures {

using namespace sqfilm;

constexpr double kRc = 4.0, kH = 10.0, kZ = 5.0;

struct Arrays {
  RowMatX3d X;
  RowMatX3i F;
  std::vector<VertexTag> tags;
  HalfedgeMesh mesh() const { return HalfedgeMesh(F, static_cast<int>(X.rows())); }
};

inline Cylinder wall() { return Cylinder{kRc, kH}; }
inline SuperQuadric object(int lam) { return SuperQuadric(lam, 1.0, Vec3(0.0, 0.0, kZ), Mat3::Identity()); }

// Faces of the band between ring `in` and ring `out` (first vertex indices, N each).
inline void band(std::vector<std::array<int, 3>>& faces, int in, int out, int N) {
  for (int i = 0; i < N; ++i) {
    const int j = (i + 1) % N;
    faces.push_back({in + i, out + i, out + j});
    faces.push_back({in + i, out + j, in + j});
  }
}

inline RowMatX3i face_array(const std::vector<std::array<int, 3>>& faces) {
  RowMatX3i F(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t k = 0; k < faces.size(); ++k)
    for (int j = 0; j < 3; ++j) F(k, j) = faces[k][j];
  return F;
}

inline Vec3 direction(int i, int N) {
  const double t = 2.0 * M_PI * i / N;
  return Vec3(std::cos(t), std::sin(t), 0.0);
}

inline Arrays disk(int N, int K) {
  Arrays a;
  a.X.resize(1 + N * K, 3);
  a.X.row(0) << 0.0, 0.0, kZ;
  a.tags.assign(1 + N * K, VertexTag::Interior);
  for (int k = 1; k <= K; ++k)
    for (int i = 0; i < N; ++i) {
      const int v = 1 + (k - 1) * N + i;
      a.X.row(v) = (Vec3(0.0, 0.0, kZ) + (kRc * k / K) * direction(i, N)).transpose();
      if (k == K) a.tags[v] = VertexTag::Wall;
    }
  std::vector<std::array<int, 3>> faces;
  for (int i = 0; i < N; ++i) faces.push_back({0, 1 + i, 1 + (i + 1) % N});
  for (int k = 1; k < K; ++k) band(faces, 1 + (k - 1) * N, 1 + k * N, N);
  a.F = face_array(faces);
  return a;
}

inline Arrays annulus(int lam, int N, int K) {
  const SuperQuadric sq = object(lam);
  Arrays a;
  a.X.resize(N * K, 3);
  a.tags.assign(N * K, VertexTag::Interior);
  for (int i = 0; i < N; ++i) {
    const Vec3 d = direction(i, N);
    // The object's surface point in direction d: radial projection is exact for a super-quadric.
    const Vec3 inner = sq.project_radial(Vec3(0.0, 0.0, kZ) + d);
    const Vec3 outer = Vec3(0.0, 0.0, kZ) + kRc * d;
    for (int k = 0; k < K; ++k) {
      const double s = static_cast<double>(k) / (K - 1);
      a.X.row(k * N + i) = ((1.0 - s) * inner + s * outer).transpose();
    }
    a.X.row(i) = inner.transpose();
    a.X.row((K - 1) * N + i) = outer.transpose();
    a.tags[i] = VertexTag::Object;
    a.tags[(K - 1) * N + i] = VertexTag::Wall;
  }
  std::vector<std::array<int, 3>> faces;
  for (int k = 0; k + 1 < K; ++k) band(faces, k * N, (k + 1) * N, N);
  a.F = face_array(faces);
  return a;
}

// The lower-bubble volume target of the tube with the object in it, halved (the rest state).
inline double target_volume(const SuperQuadric& sq) { return 0.5 * (M_PI * kRc * kRc * kH - sq.volume()); }

inline Film free_film(int N, int K, const Sizing& sizing = Sizing{0.3, 0.6, 0.3}) {
  Arrays a = disk(N, K);
  const SuperQuadric sq(2, 1.0, Vec3(0.0, 0.0, 2.0), Mat3::Identity());  // below the film
  return Film(a.mesh(), a.X, a.tags, wall(), sq, target_volume(sq), sizing);
}

inline Film attached_film(int lam, int N, int K, const Sizing& sizing = Sizing{0.3, 0.6, 0.3}) {
  Arrays a = annulus(lam, N, K);
  const SuperQuadric sq = object(lam);
  return Film(a.mesh(), a.X, a.tags, wall(), sq, target_volume(sq), sizing);
}

}  // namespace fixtures
