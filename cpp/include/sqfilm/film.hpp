// The film: connectivity, vertex positions and tags, the two constraint surfaces and the volume
// target.  Evaluation of the constrained energy (area + wall gaps) and of the lower-bubble volume
// lives here so that the minimiser, the upkeep and the bindings share one definition.
#pragma once
#include <vector>

#include "sqfilm/contact.hpp"
#include "sqfilm/functionals.hpp"
#include "sqfilm/mesh.hpp"
#include "sqfilm/surfaces.hpp"

namespace sqfilm {

// Target edge length: edge_near at the object, growing linearly with the distance from it, capped
// at edge_far; and, where the film is strongly curved, no longer than curvature_angle / kappa (an
// edge spans at most that angle of the surface's turning; 0 switches it off), but not below
// edge_min (0: edge_near / 2), which bounds the cost of a thin neck.
struct Sizing {
  double edge_near = 0.08;
  double edge_far = 0.4;
  double growth = 0.3;
  double curvature_angle = 0.0;
  double edge_min = 0.0;
  double at(const Vec3& x, const SuperQuadric& sq) const;
  double min_edge() const { return edge_min > 0 ? edge_min : 0.5 * edge_near; }
};

struct FilmEval {
  double area = 0.0;  // film triangles + wall gaps (the energy, 2 gamma = 1)
  double volume = 0.0;  // lower-bubble gas volume
  RowMatX3d grad_area, grad_volume;  // Cartesian, (n, 3)
};

struct Forces {
  Vec3 Fn = Vec3::Zero(), Fp = Vec3::Zero(), taun = Vec3::Zero(), taup = Vec3::Zero();
  double contact_length = 0.0;
};

class Film {
 public:
  Film(HalfedgeMesh mesh, RowMatX3d X, std::vector<VertexTag> tags, const Cylinder& wall,
       const SuperQuadric& object, double target_volume, const Sizing& sizing);

  const HalfedgeMesh& mesh() const { return mesh_; }
  HalfedgeMesh& mesh_mut() { return mesh_; }
  const RowMatX3d& X() const { return X_; }
  RowMatX3d& X_mut() { return X_; }
  const std::vector<VertexTag>& tags() const { return tags_; }
  std::vector<VertexTag>& tags_mut() { return tags_; }
  const Cylinder& wall() const { return wall_; }
  const SuperQuadric& object() const { return object_; }
  double target_volume() const { return target_volume_; }
  const Sizing& sizing() const { return sizing_; }
  void set_sizing(const Sizing& s) { sizing_ = s; }
  double pressure_jump() const { return dp_; }
  void set_pressure_jump(double dp) { dp_ = dp; }

  int n_vertices() const { return static_cast<int>(X_.rows()); }
  const RowMatX3i& faces() const { return faces_; }
  bool attached() const { return !object_loop_.empty(); }
  // A free film with the object in the lower bubble (after detachment): its volume is excluded.
  bool object_below() const { return object_below_; }
  void set_object_below(bool below) { object_below_ = below; }
  // Loops as vertex lists in boundary-halfedge order.
  const std::vector<int>& object_loop() const { return object_loop_; }
  const std::vector<int>& wall_loop() const { return wall_loop_; }
  const Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>& wall_edges() const { return wall_edges_; }

  // Must be called after any topology change (compresses the mesh, refreshes faces and loops).
  void refresh_topology();

  FilmEval evaluate(bool gradients, bool with_volume = true) const;
  double area() const { return evaluate(false, false).area; }
  double volume_lower() const { return evaluate(false).volume; }
  RowMatX3d object_loop_points() const;
  LoopIntegrals loop_integrals(bool gradients, bool with_cone = true) const;
  Forces forces() const;  // from the current film and pressure jump
  // The minimiser evaluates the cone volume many times per solve with the loop barely moving, so
  // the film keeps one pole fan (its reference loop) and adds the strip swept since (see
  // cone_volume_change).  The value depends on the reference only through quadrature error;
  // resetting it at the start of every solve keeps a solve a function of its input film.
  // The cache makes const evaluation write: one Film must not be evaluated from two threads.
  void reset_cone_reference() const { cone_ref_.valid = false; }

  // Move the object to a new pose; contact vertices are carried rigidly and re-projected.
  void set_object_pose(const Vec3& centre, const Mat3& R);

  // Project every boundary vertex onto its surface.
  void project_boundary();
  Vec3 project(int v, const Vec3& x) const;
  Vec3 surface_normal(int v, const Vec3& x) const;  // outward normal of v's constraint surface
  double surface_curvature(int v, const Vec3& x, const Vec3& d) const;

  // Unit vertex normals (area weighted), (n, 3).
  RowMatX3d vertex_normals() const;
  // Lumped vertex areas (one third of the incident faces).
  VecXd vertex_areas() const;

  // Throws Error if connectivity is broken, a boundary vertex is off its surface by more than
  // tol, a tag disagrees with the boundary structure, or a face is degenerate.
  void validate(double tol = 1e-12) const;

 private:
  HalfedgeMesh mesh_;
  RowMatX3d X_;
  std::vector<VertexTag> tags_;
  Cylinder wall_;
  SuperQuadric object_;
  double target_volume_;
  Sizing sizing_;
  double dp_ = 0.0;
  bool object_below_ = false;
  RowMatX3i faces_;
  std::vector<int> object_loop_, wall_loop_;
  Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor> wall_edges_;
  struct ConeReference {
    bool valid = false;
    RowMatX3d loop_body;  // R^T (loop - c): the reference loop in the object's body frame
    double volume = 0.0;
  };
  mutable ConeReference cone_ref_;
  double cone_volume_lower(const RowMatX3d& loop) const;
};

// Detachment: the film with its contact hole closed by a fan around a new vertex at the loop's
// centroid (every former contact vertex becomes interior), the object now in the lower bubble.
Film close_contact_hole(const Film& attached);

}  // namespace sqfilm
