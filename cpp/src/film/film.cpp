#include "sqfilm/film/film.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "sqfilm/geometry/wetted_area.hpp"

namespace sqfilm {

namespace {
RowMatX3d same_size(const HalfedgeMesh& mesh, RowMatX3d X, const std::vector<VertexTag>& tags) {
  if (mesh.n_vertices_capacity() != X.rows() || static_cast<Eigen::Index>(tags.size()) != X.rows())
    throw Error("Film: positions, tags and mesh disagree in size");
  return X;
}
}  // namespace

Film::Film(HalfedgeMesh mesh, RowMatX3d X, std::vector<VertexTag> tags, const Cylinder& wall,
           const SuperQuadric& object, double target_volume, const Sizing& sizing)
    : mesh_(std::move(mesh)),
      X_(mesh_, same_size(mesh_, std::move(X), tags)),
      tags_(mesh_, std::move(tags)),
      wall_(wall),
      object_(object),
      target_volume_(target_volume),
      sizing_(sizing) {
  refresh_topology();
}

Film::Film(const Film& o)
    : mesh_(o.mesh_),
      X_(mesh_, o.X_),
      tags_(mesh_, o.tags_),
      wall_(o.wall_),
      object_(o.object_),
      target_volume_(o.target_volume_),
      sizing_(o.sizing_),
      dp_(o.dp_),
      object_below_(o.object_below_),
      faces_(o.faces_),
      object_loop_(o.object_loop_),
      wall_loop_(o.wall_loop_),
      wall_edges_(o.wall_edges_),
      cone_ref_(o.cone_ref_),
      path_term_(o.path_term_),
      linearisation_(o.linearisation_),
      contact_angle_(o.contact_angle_),
      wetting_(o.wetting_),
      wet_ref_(o.wet_ref_),
      surface_area_(o.surface_area_) {}

Film& Film::operator=(const Film& o) {
  if (this != &o) *this = Film(o);
  return *this;
}

void Film::set_path_term(PathTerm term) {
  if (!term.empty() && term.correction.rows() != n_vertices())
    throw Error("Film::set_path_term: the correction needs one row per vertex (" + std::to_string(n_vertices()) +
                "), got " + std::to_string(term.correction.rows()));
  if (!term.correction.allFinite() || !std::isfinite(term.dmu) || !term.dcentre.allFinite() ||
      !term.drotation.allFinite())
    throw Error("Film::set_path_term: the term must be finite");
  path_term_ = std::move(term);
}

VertexData<Vec3> Film::path_term_data() const {
  const Vec3 unset = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  if (path_term_.empty()) return VertexData<Vec3>(mesh_, unset);
  std::vector<Vec3> rows(static_cast<size_t>(path_term_.correction.rows()));
  for (size_t v = 0; v < rows.size(); ++v) rows[v] = path_term_.correction.row(static_cast<Eigen::Index>(v)).transpose();
  return VertexData<Vec3>(mesh_, std::move(rows), unset);
}

void Film::restore_path_term(const VertexData<Vec3>& carried) {
  if (path_term_.empty()) return;
  const int n = n_vertices();
  std::vector<Vec3> c(carried.values().begin(), carried.values().begin() + n);
  std::vector<Halfedge> ring;
  // New vertices take their set neighbours' mean, pass by pass (a new vertex may have none yet).
  for (bool left = true; left;) {
    left = false;
    std::vector<std::pair<int, Vec3>> filled;
    for (Vertex v : mesh_.vertices()) {
      if (c[v.idx()].allFinite()) continue;
      mesh_.outgoing(v, ring);
      Vec3 same = Vec3::Zero(), any = Vec3::Zero();
      int n_same = 0, n_any = 0;
      for (Halfedge g : ring) {
        const Vertex w = mesh_.head(g);
        if (!c[w.idx()].allFinite()) continue;
        any += c[w.idx()];
        ++n_any;
        if (tags_[w] == tags_[v]) {
          same += c[w.idx()];
          ++n_same;
        }
      }
      if (n_any == 0) {
        left = true;
        continue;
      }
      filled.emplace_back(v.idx(), n_same > 0 ? Vec3(same / n_same) : Vec3(any / n_any));
    }
    if (filled.empty()) break;  // vertices with no set vertex around them at all: none left to copy
    for (const auto& [v, x] : filled) c[v] = x;
  }
  RowMatX3d correction(n, 3);
  for (int v = 0; v < n; ++v) {
    if (!c[v].allFinite()) {
      path_term_ = PathTerm{};
      return;
    }
    correction.row(v) = c[v].transpose();
  }
  path_term_.correction = std::move(correction);
}

void Film::set_linearisation(Linearisation lin) {
  if (!lin.empty() && lin.points.rows() != n_vertices())
    throw Error("Film::set_linearisation: the points need one row per vertex (" + std::to_string(n_vertices()) +
                "), got " + std::to_string(lin.points.rows()));
  if (!lin.points.allFinite() || !std::isfinite(lin.mu) || !(lin.shift >= 0.0) || !std::isfinite(lin.shift))
    throw Error("Film::set_linearisation: the points and the multiplier must be finite, the shift finite and >= 0");
  linearisation_ = std::move(lin);
}

void Film::refresh_topology() {
  linearisation_ = Linearisation{};  // a factorisation of the old connectivity
  mesh_.compress();  // X_ and tags_ are permuted along
  faces_ = mesh_.to_face_array();
  object_loop_.clear();
  wall_loop_.clear();
  for (const auto& loop : mesh_.boundary_loops()) {
    const VertexTag t = tags_[mesh_.tail(loop.front())];
    std::vector<int>& dst = (t == VertexTag::Object) ? object_loop_ : wall_loop_;
    if (t == VertexTag::Interior) throw Error("Film: a boundary loop has an interior-tagged vertex");
    if (!dst.empty()) throw Error("Film: more than one boundary loop on the same surface");
    for (Halfedge h : loop) dst.push_back(mesh_.tail(h).idx());
  }
  wall_edges_.resize(static_cast<Eigen::Index>(wall_loop_.size()), 2);
  for (size_t i = 0; i < wall_loop_.size(); ++i) {
    wall_edges_(i, 0) = wall_loop_[i];
    wall_edges_(i, 1) = wall_loop_[(i + 1) % wall_loop_.size()];
  }
}

RowMatX3d Film::object_loop_points() const {
  RowMatX3d P(static_cast<Eigen::Index>(object_loop_.size()), 3);
  const RowMatX3d& X = this->X();
  for (size_t i = 0; i < object_loop_.size(); ++i) P.row(i) = X.row(object_loop_[i]);
  return P;
}

LoopIntegrals Film::loop_integrals(bool gradients, bool with_cone) const {
  const RowMatX3d loop = object_loop_points();
  LoopIntegrals li = sqfilm::loop_integrals(object_, loop, gradients, ConeQuadrature(), false);
  if (with_cone) li.cone_volume_lower = cone_volume_lower(loop);
  return li;
}

LoopIntegrals Film::loop_energy_terms(bool gradients, bool with_cone) const {
  const RowMatX3d loop = object_loop_points();
  LoopIntegrals li = sqfilm::loop_energy_terms(object_, loop, gradients, ConeQuadrature(), false);
  if (with_cone) li.cone_volume_lower = cone_volume_lower(loop);
  return li;
}

double Film::cone_volume_lower(const RowMatX3d& loop) const {
  // A sphere's fan is closed-form solid angles: nothing to save.
  if (object_.is_sphere()) return sqfilm::cone_volume_lower(object_, loop);
  static const ConeQuadrature fan_rule = ConeQuadrature::reference_fan();
  // The strip formula holds for any two loops of one length around one object; the displacement
  // bound keeps the strips narrow, where they are cheap and as accurate as a new fan.  The
  // reference is kept in the object's body frame: a loop carried rigidly with the object has the
  // same cone volume, so a new pose needs no new fan.
  ConeReference& ref = cone_ref_;
  const Vec3& c = object_.centre();
  const Mat3& R = object_.rotation();
  if (ref.valid && loop.rows() >= 3 && ref.loop_body.rows() == loop.rows()) {
    RowMatX3d ref_world = (ref.loop_body * R.transpose()).rowwise() + c.transpose();
    if ((loop - ref_world).rowwise().norm().maxCoeff() <= 0.2 * object_.scale())
      return ref.volume + cone_volume_change(object_, ref_world, loop);
  }
  ref.valid = true;
  ref.loop_body = (loop.rowwise() - c.transpose()) * R;
  ref.volume = sqfilm::cone_volume_lower(object_, loop, fan_rule);
  ref.rebases = 0;
  return ref.volume;
}

void Film::set_contact_angle(double theta) {
  if (!(theta > 0.0 && theta < M_PI))
    throw Error("contact_angle must be in (0, pi) rad, got " + std::to_string(theta));
  contact_angle_ = theta;
  wetting_ = theta == M_PI / 2 ? 0.0 : std::cos(theta);
}

void Film::wetted_fan(const RowMatX3d& loop) const {
  // The fan is taken at the loop as the body frame gives it back, so that the reference is the
  // same function of loop_body however it was set.
  static const ConeQuadrature fan_rule = ConeQuadrature::reference_fan();
  const Vec3& c = object_.centre();
  const Mat3& R = object_.rotation();
  wet_ref_.valid = true;
  wet_ref_.loop_body = (loop.rowwise() - c.transpose()) * R;
  const RowMatX3d world = (wet_ref_.loop_body * R.transpose()).rowwise() + c.transpose();
  if (surface_area_ < 0.0) surface_area_ = object_surface_area(object_, fan_rule);
  wet_ref_.area = sqfilm::wetted_area(object_, world, fan_rule, surface_area_);
}

double Film::wetted_area(const RowMatX3d& loop) const {
  if (loop.rows() < 3) return 0.0;
  const Vec3& c = object_.centre();
  const Mat3& R = object_.rotation();
  if (wet_ref_.valid && wet_ref_.loop_body.rows() == loop.rows()) {
    const RowMatX3d ref_world = (wet_ref_.loop_body * R.transpose()).rowwise() + c.transpose();
    if ((loop - ref_world).rowwise().norm().maxCoeff() <= 0.2 * object_.r_s())
      return wet_ref_.area + wetted_area_change(object_, ref_world, loop);
  }
  wetted_fan(loop);
  return wet_ref_.area;
}

double Film::wetted_area() const { return attached() ? wetted_area(object_loop_points()) : 0.0; }

void Film::rebase_cone_reference() const {
  if (attached() && wetting_ != 0.0) wetted_fan(object_loop_points());
  if (!attached() || object_.is_sphere()) return;
  ConeReference& ref = cone_ref_;
  if (ref.valid && ref.rebases >= kMaxConeRebases) ref.valid = false;  // time for a new fan
  const RowMatX3d loop = object_loop_points();
  const double volume = cone_volume_lower(loop);  // the present reference plus a strip, or a new fan
  const RowMatX3d body = (loop.rowwise() - object_.centre().transpose()) * object_.rotation();
  if (ref.loop_body.rows() == body.rows() && ref.loop_body == body) return;  // a new fan, or no move
  ref.loop_body = body;
  ref.volume = volume;
  ++ref.rebases;
}

Film::ConeReferenceState Film::cone_reference() const {
  if (!cone_ref_.valid) return {RowMatX3d(0, 3), 0.0, 0};
  return {cone_ref_.loop_body, cone_ref_.volume, cone_ref_.rebases};
}

void Film::set_cone_reference(const ConeReferenceState& state) {
  cone_ref_.valid = state.loop_body.rows() >= 3;
  cone_ref_.loop_body = state.loop_body;
  cone_ref_.volume = state.volume;
  cone_ref_.rebases = state.rebases;
}

FilmEval Film::evaluate(bool gradients, bool with_volume) const {
  FilmEval e;
  RowMatX3d ga_gap, gv_gap;
  const RowMatX3d& X = this->X();
  e.area = film_area(X, faces_, gradients ? &e.grad_area : nullptr);
  e.volume = with_volume ? film_column_volume(X, faces_, gradients ? &e.grad_volume : nullptr) : 0.0;
  const GapTerms gap = wall_gap(X, wall_edges_, wall_.radius, gradients ? &ga_gap : nullptr,
                                gradients ? &gv_gap : nullptr);
  e.area += gap.area;
  e.volume += gap.volume;
  if (gradients) {
    e.grad_area += ga_gap;
    e.grad_volume += gv_gap;
  }
  if (!attached() && object_below_ && with_volume) e.volume -= object_.volume();
  if (attached()) {
    const LoopIntegrals li = loop_energy_terms(gradients, with_volume);
    e.volume += li.cap_column_volume - li.cone_volume_lower;
    e.area -= li.sliver_area;
    if (gradients) {
      for (size_t i = 0; i < object_loop_.size(); ++i) {
        e.grad_volume.row(object_loop_[i]) +=
            li.grad_cap_column_volume.row(i) - li.grad_cone_volume_lower.row(i);
        e.grad_area.row(object_loop_[i]) -= li.grad_sliver_area.row(i);
      }
    }
    if (wetting_ != 0.0) {
      const RowMatX3d loop = object_loop_points();
      e.area -= wetting_ * wetted_area(loop);
      if (gradients) {
        const RowMatX3d g = wetted_area_gradient(object_, loop);
        for (size_t i = 0; i < object_loop_.size(); ++i) e.grad_area.row(object_loop_[i]) -= wetting_ * g.row(i);
      }
    }
  }
  return e;
}

Forces Film::forces() const {
  if (!attached()) return Forces();
  return forces(loop_integrals(false, false));
}

Forces Film::forces(const LoopIntegrals& li) const {
  Forces f;
  if (!attached()) return f;
  f.Fn = li.network_force;
  f.taun = li.network_torque;
  if (wetting_ != 0.0) {
    // Young's law: the film leaves the object along sin(theta) n - cos(theta) mu, so its tension
    // pulls the line (and the object) that way; -dE/dpose gives the same at equilibrium (the
    // film's pull along n, and the wetting term's along the object when the line slides).
    const ConormalIntegrals mu = surface_conormal(object_, object_loop_points());
    const double sn = std::sin(contact_angle_);
    f.Fn = sn * li.network_force - wetting_ * mu.force;
    f.taun = sn * li.network_torque - wetting_ * mu.torque;
  }
  f.Fp = -dp_ * li.vector_area_lower;
  f.taup = -dp_ * li.moment_lower;
  f.contact_length = li.length;
  return f;
}

void Film::set_object_pose(const Vec3& centre, const Mat3& R) {
  // The cone-volume reference is kept in the body frame, so it moves with the object unchanged.
  const Vec3 c0 = object_.centre();
  const Mat3 dR = R * object_.rotation().transpose();
  object_ = object_.moved(centre, R);
  for (Vertex v : mesh_.vertices()) {
    if (tags_[v] != VertexTag::Object) continue;
    X_.set(v, object_.project(centre + dR * (X_[v] - c0)));
  }
}

Vec3 Film::project(Vertex v, const Vec3& x) const {
  switch (tags_[v]) {
    case VertexTag::Wall: return wall_.project(x);
    case VertexTag::Object: return object_.project(x);
    default: return x;
  }
}

Vec3 Film::surface_normal(Vertex v, const Vec3& x) const {
  switch (tags_[v]) {
    case VertexTag::Wall: return wall_.normal(x);
    case VertexTag::Object: return object_.normal(x);
    default: return Vec3::Zero();
  }
}

double Film::surface_curvature(Vertex v, const Vec3& x, const Vec3& d) const {
  switch (tags_[v]) {
    case VertexTag::Wall: return wall_.normal_curvature(x, d);
    case VertexTag::Object: return object_.normal_curvature(x, d);
    default: return 0.0;
  }
}

void Film::project_boundary() {
  for (Vertex v : mesh_.vertices())
    if (tags_[v] != VertexTag::Interior) X_.set(v, project(v, X_[v]));
}

RowMatX3d Film::vertex_normals_at(const RowMatX3d& X) const {
  if (X.rows() != n_vertices()) throw Error("Film::vertex_normals_at: one row per vertex expected");
  RowMatX3d N = RowMatX3d::Zero(X.rows(), 3);
  for (Eigen::Index k = 0; k < faces_.rows(); ++k) {
    const Vec3 a = X.row(faces_(k, 0)), b = X.row(faces_(k, 1)), c = X.row(faces_(k, 2));
    const Vec3 u = (b - a).cross(c - a);
    for (int j = 0; j < 3; ++j) N.row(faces_(k, j)) += u.transpose();
  }
  for (Eigen::Index v = 0; v < N.rows(); ++v) {
    const double n = N.row(v).norm();
    if (n > 0) N.row(v) /= n;
  }
  return N;
}

VecXd Film::vertex_areas() const {
  const RowMatX3d& X = this->X();
  VecXd M = VecXd::Zero(X.rows());
  for (Eigen::Index k = 0; k < faces_.rows(); ++k) {
    const Vec3 a = X.row(faces_(k, 0)), b = X.row(faces_(k, 1)), c = X.row(faces_(k, 2));
    const double A = 0.5 * (b - a).cross(c - a).norm();
    for (int j = 0; j < 3; ++j) M[faces_(k, j)] += A / 3.0;
  }
  return M;
}

void Film::validate(double tol) const {
  mesh_.validate();
  if (!mesh_.is_compact()) throw Error("film invalid: the mesh has tombstones");
  const RowMatX3d& X = this->X();
  for (Vertex v : mesh_.vertices()) {
    const std::string name = std::to_string(v.idx());
    const bool bd = mesh_.is_boundary(v);
    const VertexTag t = tags_[v];
    if (bd != (t != VertexTag::Interior))
      throw Error("film invalid: vertex " + name + " tag disagrees with the boundary");
    const Vec3 x = X_[v];
    if (!x.allFinite()) throw Error("film invalid: vertex " + name + " is not finite");
    if (t == VertexTag::Wall && std::abs(wall_.level(x)) > tol * wall_.radius)
      throw Error("film invalid: wall vertex " + name + " is off the wall by " + std::to_string(wall_.level(x)));
    if (t == VertexTag::Object && std::abs(object_.level(x)) > tol * object_.scale())
      throw Error("film invalid: contact vertex " + name + " is off the object by " +
                  std::to_string(object_.level(x)));
  }
  for (Eigen::Index k = 0; k < faces_.rows(); ++k) {
    const Vec3 a = X.row(faces_(k, 0)), b = X.row(faces_(k, 1)), c = X.row(faces_(k, 2));
    if (!((b - a).cross(c - a).norm() > 0.0))
      throw Error("film invalid: face " + std::to_string(k) + " is degenerate");
  }
}

Film close_contact_hole(const Film& f) {
  if (!f.attached()) throw Error("close_contact_hole: the film has no contact loop");
  const auto& loop = f.object_loop();
  const int n = f.n_vertices(), m = static_cast<int>(loop.size());
  RowMatX3d X(n + 1, 3);
  X.topRows(n) = f.X();
  Vec3 c = Vec3::Zero();
  for (int v : loop) c += f.X().row(v).transpose();
  X.row(n) = (c / m).transpose();
  std::vector<VertexTag> tags = f.tags().values();
  for (int v : loop) tags[v] = VertexTag::Interior;
  tags.push_back(VertexTag::Interior);
  const RowMatX3i& F0 = f.faces();
  RowMatX3i F(F0.rows() + m, 3);
  F.topRows(F0.rows()) = F0;
  // The loop runs along the boundary halfedges, so (loop_i, loop_{i+1}, centre) pairs each
  // boundary edge with the opposite direction of its film face: consistent orientation.
  for (int i = 0; i < m; ++i) F.row(F0.rows() + i) << loop[i], loop[(i + 1) % m], n;
  Film out(HalfedgeMesh(F, n + 1), std::move(X), std::move(tags), f.wall(), f.object(),
           f.target_volume(), f.sizing());
  out.set_object_below(true);
  out.set_contact_angle(f.contact_angle());
  return out;
}

}  // namespace sqfilm
