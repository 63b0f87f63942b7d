// The film: connectivity with its per-vertex positions and tags, the two constraint surfaces and
// the volume target.  The constrained energy (area + wall gaps) and the lower-bubble volume are
// evaluated here so that the minimiser, the upkeep and the bindings share one definition.
//
// The positions and tags are MeshData of the film's mesh: they follow every split, collapse and
// compress.  Between operations the film is compact, so X() is the dense (n, 3) array of its
// vertices and faces() the dense face array; both, the boundary loops and the wall edges are
// rebuilt by edit_topology() after every change of the connectivity.
#pragma once
#include <cmath>
#include <cstdint>
#include <vector>

#include "sqfilm/film/sizing.hpp"
#include "sqfilm/geometry/contact.hpp"
#include "sqfilm/geometry/functionals.hpp"
#include "sqfilm/geometry/surfaces.hpp"
#include "sqfilm/mesh/halfedge_mesh.hpp"
#include "sqfilm/mesh/mesh_data.hpp"

namespace sqfilm {

struct FilmEval {
  // The energy (2 gamma = 1): film triangles + wall gaps, minus cos(theta) |S_lower| when the
  // contact angle theta is not a right angle (see Film::contact_angle).
  double area = 0.0;
  double volume = 0.0;  // lower-bubble gas volume
  RowMatX3d grad_area, grad_volume;  // Cartesian, (n, 3)
};

// The film's force and torque on the object (2 gamma = 1), torques about the object's centre.
struct Forces {
  // network: the tension pulling along the contact line, sin(theta) n - cos(theta) mu per length
  // (n the object's normal, mu the conormal of S_lower pointing out of it; see Film::forces)
  Vec3 Fn = Vec3::Zero();
  Vec3 Fp = Vec3::Zero();  // pressure: -dp times the vector area of the object below the line
  Vec3 taun = Vec3::Zero(), taup = Vec3::Zero();
  double contact_length = 0.0;
};

using EdgeArray = Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>;

class Film {
 public:
  // mesh: the connectivity; X: one row per vertex of mesh; tags: one per vertex.  Vertices that
  // no face uses are dropped.
  Film(HalfedgeMesh mesh, RowMatX3d X, std::vector<VertexTag> tags, const Cylinder& wall,
       const SuperQuadric& object, double target_volume, const Sizing& sizing);
  Film(const Film& other);
  Film& operator=(const Film& other);
  Film(Film&&) noexcept = default;
  Film& operator=(Film&&) noexcept = default;

  const HalfedgeMesh& mesh() const { return mesh_; }
  int n_vertices() const { return static_cast<int>(X_.size()); }
  // (n, 3) vertex positions, row v for Vertex(v).
  const RowMatX3d& X() const { return X_.dense(); }
  Vec3 position(Vertex v) const { return X_[v]; }
  void set_position(Vertex v, const Vec3& x) { X_.set(v, x); }
  void set_positions(const Eigen::Ref<const RowMatX3d>& X) { X_.assign(X); }
  const VertexData<VertexTag>& tags() const { return tags_; }
  VertexTag tag(Vertex v) const { return tags_[v]; }

  const Cylinder& wall() const { return wall_; }
  const SuperQuadric& object() const { return object_; }
  double target_volume() const { return target_volume_; }
  const Sizing& sizing() const { return sizing_; }
  void set_sizing(const Sizing& s) { sizing_ = s; }
  // The contact angle theta on the object, measured through the lower bubble (0 < theta < pi;
  // pi/2 by default).  The energy is A - cos(theta) |S_lower|: Young's law at the contact line
  // is its stationarity under moves of the line along the object.  At pi/2 exactly the wetting
  // term is not evaluated at all.
  double contact_angle() const { return contact_angle_; }
  void set_contact_angle(double theta);
  // cos(theta), exactly 0 at theta = pi/2.
  double wetting() const { return wetting_; }
  // |S_lower| of the current loop (0 when free).
  double wetted_area() const;
  double pressure_jump() const { return dp_; }
  void set_pressure_jump(double dp) { dp_ = dp; }

  // (m, 3) vertex indices of the faces, counter-clockwise seen from the upper bubble.
  const RowMatX3i& faces() const { return faces_; }
  bool attached() const { return !object_loop_.empty(); }
  // A free film with the object in the lower bubble (after detachment): its volume is excluded.
  bool object_below() const { return object_below_; }
  void set_object_below(bool below) { object_below_ = below; }
  // The boundary loops as vertex indices in boundary-halfedge order.
  const std::vector<int>& object_loop() const { return object_loop_; }
  const std::vector<int>& wall_loop() const { return wall_loop_; }
  // Consecutive wall-loop vertices, (k, 2).
  const EdgeArray& wall_edges() const { return wall_edges_; }

  // What an edit of the connectivity may change: the mesh and the per-vertex data that follows
  // it.  The film's own surfaces and sizing stay readable through the film.
  struct TopologyEdit {
    HalfedgeMesh& mesh;
    VertexPositions& X;
    VertexData<VertexTag>& tags;
  };
  // Runs fn(TopologyEdit&), then compresses the mesh and rebuilds the faces, loops and wall
  // edges from it (also when fn throws), so that they cannot be left out of step.  While fn
  // runs, faces(), the loops and the wall edges are empty, and X() throws once the mesh has new
  // or deleted vertices.
  template <class Fn>
  void edit_topology(Fn&& fn);

  FilmEval evaluate(bool gradients, bool with_volume = true) const;
  double area() const { return evaluate(false, false).area; }
  double volume_lower() const { return evaluate(false).volume; }
  RowMatX3d object_loop_points() const;
  LoopIntegrals loop_integrals(bool gradients, bool with_cone = true) const;
  LoopIntegrals loop_energy_terms(bool gradients, bool with_cone = true) const;  // see sqfilm::loop_energy_terms
  Forces forces() const;  // from the current film and pressure jump
  // The same from the film's loop integrals (loop_integrals(false, false)), for a caller that needs
  // them too: they are the expensive part.
  Forces forces(const LoopIntegrals& li) const;
  // The minimiser evaluates the cone volume many times per solve with the loop barely moving, so
  // the film keeps one pole fan (its reference loop, in the object's body frame) and adds the
  // strip swept since (see cone_volume_change).  The value depends on the reference only through
  // quadrature error.  equilibrate resets it, so that a solve is a function of its input film;
  // the warm path (equilibrate_at) keeps it from pose to pose (a new fan costs as much as a warm
  // pose) and rebases it at each pose, so it is part of the film's state: a checkpoint that must
  // continue bit for bit saves it (cone_reference) and restores it (set_cone_reference).
  // The cache makes const evaluation write: one Film must not be evaluated from two threads.
  void reset_cone_reference() const {
    cone_ref_.valid = false;
    wet_ref_.valid = false;
  }
  // Makes the current loop the reference, its volume the present reference's plus the strip
  // between the two (narrow when the loop moved little since: the strips of the evaluations that
  // follow stay narrow and cheap).  Each rebase adds a strip's quadrature error (below 1e-11 for
  // a pose step): after kMaxConeRebases of them the next evaluation makes a new fan instead.
  void rebase_cone_reference() const;
  static constexpr int kMaxConeRebases = 32;
  struct ConeReferenceState {
    RowMatX3d loop_body;  // (m, 3) in the body frame; empty: no reference
    double volume = 0.0;
    int rebases = 0;
  };
  ConeReferenceState cone_reference() const;
  void set_cone_reference(const ConeReferenceState& state);

  // The equilibrium path's second-order term for the warm predictor (predictor.hpp): what the
  // corrector added to the last warm pose's first-order prediction, per vertex and for the
  // multiplier, with that pose's move (the centre's and the rotation vector's changes).  Empty on
  // a new film.  It follows the mesh through edit_topology: a vertex keeps its row, and a vertex
  // the edit adds gets the mean of its neighbours' (of its own kind where it has such neighbours):
  // the term is a smooth field over the film, and remeshing changes where it is sampled, not what
  // it is.  Like the cone reference it is part of the film's state: a checkpoint that must
  // continue bit for bit saves and restores it.
  struct PathTerm {
    RowMatX3d correction;  // (n, 3); empty: none
    double dmu = 0.0;
    Vec3 dcentre = Vec3::Zero();
    Vec3 drotation = Vec3::Zero();
    bool empty() const { return correction.rows() == 0; }
  };
  const PathTerm& path_term() const { return path_term_; }
  void set_path_term(PathTerm term);  // an empty term, or one row per vertex
  void clear_path_term() { path_term_ = PathTerm{}; }

  // Where the solver's last factorisation of this film's reduced Hessian was made: the vertices
  // and the multiplier it was assembled at (the Newton directions are the film normals there,
  // projected onto the constraint surfaces), the inertia correction's shift, and the token of that
  // factorisation (KktFactorisation::token).  The next warm pose's predictor solves with that
  // factorisation while the solver still holds it, and rebuilds it from this point when it does
  // not (a film restored from a checkpoint, or one of several films on a thread): the prediction
  // is then the same to round-off.  Empty on a new film and after any change of the mesh.
  struct Linearisation {
    RowMatX3d points;  // (n, 3); empty: none
    double mu = 0.0;
    double shift = 0.0;  // in the units of RegularisationOptions
    std::uint64_t token = 0;  // 0: no factorisation held for it
    bool empty() const { return points.rows() == 0; }
  };
  const Linearisation& linearisation() const { return linearisation_; }
  void set_linearisation(Linearisation lin);  // an empty one, or one row per vertex

  // Move the object to a new pose; contact vertices are carried rigidly and re-projected.
  void set_object_pose(const Vec3& centre, const Mat3& R);

  // Project every boundary vertex onto its surface.
  void project_boundary();
  // x projected onto the constraint surface of v (x itself for an interior vertex).
  Vec3 project(Vertex v, const Vec3& x) const;
  Vec3 surface_normal(Vertex v, const Vec3& x) const;  // outward normal of v's constraint surface
  double surface_curvature(Vertex v, const Vec3& x, const Vec3& d) const;

  // Unit vertex normals (area weighted), (n, 3); of the film with its vertices at X (n, 3).
  RowMatX3d vertex_normals() const { return vertex_normals_at(X()); }
  RowMatX3d vertex_normals_at(const RowMatX3d& X) const;
  // Lumped vertex areas (one third of the incident faces).
  VecXd vertex_areas() const;

  // Throws Error if connectivity is broken, a boundary vertex is off its surface by more than
  // tol, a tag disagrees with the boundary structure, or a face is degenerate.
  void validate(double tol = 1e-12) const;

 private:
  void refresh_topology();
  // The path term as data that follows the mesh through an edit, and the term rebuilt from it.
  VertexData<Vec3> path_term_data() const;
  void restore_path_term(const VertexData<Vec3>& carried);

  // The mesh before the data attached to it: members are built, and moved, in this order.
  HalfedgeMesh mesh_;
  VertexPositions X_;
  VertexData<VertexTag> tags_;
  Cylinder wall_;
  SuperQuadric object_;
  double target_volume_;
  Sizing sizing_;
  double dp_ = 0.0;
  bool object_below_ = false;
  RowMatX3i faces_;
  std::vector<int> object_loop_, wall_loop_;
  EdgeArray wall_edges_;
  struct ConeReference {
    bool valid = false;
    RowMatX3d loop_body;  // R^T (loop - c): the reference loop in the object's body frame
    double volume = 0.0;
    int rebases = 0;  // strips chained onto the last fan by rebase_cone_reference
  };
  mutable ConeReference cone_ref_;
  PathTerm path_term_;
  Linearisation linearisation_;
  double cone_volume_lower(const RowMatX3d& loop) const;
  double contact_angle_ = M_PI / 2;
  double wetting_ = 0.0;
  // The wetted area's reference, as the cone volume's: a fan at a loop kept in the body frame,
  // the strip since added.  Always a fresh fan at the loop it holds (never chained), so that it is
  // a function of that loop alone: it needs no place in a checkpoint, since each pose rebases it
  // at the loop the pose starts from (rebase_cone_reference).
  struct WettedReference {
    bool valid = false;
    RowMatX3d loop_body;
    double area = 0.0;
  };
  mutable WettedReference wet_ref_;
  mutable double surface_area_ = -1.0;  // of the object (pose-independent), once computed
  double wetted_area(const RowMatX3d& loop) const;
  void wetted_fan(const RowMatX3d& loop) const;
};

template <class Fn>
void Film::edit_topology(Fn&& fn) {
  faces_.resize(0, 3);
  object_loop_.clear();
  wall_loop_.clear();
  wall_edges_.resize(0, 2);
  VertexData<Vec3> carried = path_term_data();
  TopologyEdit edit{mesh_, X_, tags_};
  try {
    fn(edit);
  } catch (...) {
    path_term_ = PathTerm{};
    refresh_topology();
    throw;
  }
  refresh_topology();
  restore_path_term(carried);
}

// Detachment: the film with its contact hole closed by a fan around a new vertex at the loop's
// centroid (every former contact vertex becomes interior), the object now in the lower bubble.
Film close_contact_hole(const Film& attached);

}  // namespace sqfilm
