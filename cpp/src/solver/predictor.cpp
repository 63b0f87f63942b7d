#include "sqfilm/solver/predictor.hpp"

#include <algorithm>
#include <cmath>

#include "sqfilm/solver/minimizer.hpp"
#include "workspace.hpp"

namespace sqfilm {

namespace {

// The directions D with the contact vertices' rows turned by dR (they are fixed in the object).
RowMatX3d carried_directions(const Film& f, const RowMatX3d& D, const Mat3& dR) {
  RowMatX3d out = D;
  for (int v = 0; v < f.n_vertices(); ++v)
    if (f.tag(Vertex(v)) == VertexTag::Object) out.row(v) = (dR * D.row(v).transpose()).transpose();
  return out;
}

Vec3 rotation_vector(const Mat3& dR) {
  const Eigen::AngleAxisd aa(dR);
  return aa.angle() * aa.axis();
}

// The last pose's correction (Film::path_term) scaled to this move, added to the first-order
// prediction in the film; object vertices' corrections are turned with the object.
void add_path_term(Film& f, detail::SolveWorkspace& ws, const Mat3& dR, double min_alignment) {
  const Film::PathTerm& term = f.path_term();
  if (term.empty() || term.correction.rows() != f.n_vertices()) return;
  const double L = f.object().scale();  // rotation in units of the surface's displacement
  Eigen::Matrix<double, 6, 1> now, last;
  now << ws.dcentre, L * ws.drotation;
  last << term.dcentre, L * term.drotation;
  const double nn = now.norm(), nl = last.norm();
  if (!(nn > 0 && nl > 0) || now.dot(last) < min_alignment * nn * nl) return;
  const double s = now.dot(last) / (nl * nl);
  if (s < 0.5 || s > 2.0) return;
  const double s2 = s * s;
  for (int v = 0; v < f.n_vertices(); ++v) {
    Vec3 d = term.correction.row(v).transpose();
    if (f.tag(Vertex(v)) == VertexTag::Object) d = dR * d;
    f.set_position(Vertex(v), f.project(Vertex(v), ws.first_order.row(v).transpose() + s2 * d));
  }
  ws.mu += s2 * term.dmu;
}

}  // namespace

void pose_between(const Vec3& c0, const Mat3& R0, const Vec3& c1, const Mat3& R1, double s, Vec3& c, Mat3& R) {
  const Eigen::AngleAxisd aa(Mat3(R1 * R0.transpose()));
  c = c0 + s * (c1 - c0);
  R = Eigen::AngleAxisd(s * aa.angle(), aa.axis()).toRotationMatrix() * R0;
}

double contact_displacement(const Film& f, const Vec3& centre, const Mat3& R) {
  const Vec3 c0 = f.object().centre();
  const Mat3 dR = R * f.object().rotation().transpose();
  double move = 0.0;
  for (int v : f.object_loop()) {
    const Vec3 x = f.X().row(v).transpose();
    move = std::max(move, (centre + dR * (x - c0) - x).norm());
  }
  return move;
}

namespace {

// The factorisation of the film's last linearisation, rebuilt from where it was made (a film whose
// factorisation the thread no longer holds): the same Hessian to round-off, so that the prediction
// does not depend on whether the film came from a checkpoint.  Counted as a Newton iteration.
bool rebuild_linearisation(Film& f, const Film::Linearisation& lin, const RowMatX3d& normals,
                           const SolverOptions& o, detail::SolveWorkspace& ws, SolveReport& rep) {
  const RowMatX3d X = f.X();
  f.set_positions(lin.points);
  const FilmEval e = detail::evaluate_counted(f, rep);
  const ReducedModel m = reduce_along(f, e, newton_directions(f, normals));
  ws.hessian.assemble(f, e, m.D, lin.mu);
  const int before = ws.kkt.factorisations();
  const bool ok = ws.kkt.factorise_with_shift(ws.hessian.matrix(), m.M, m.b, o.regularisation, lin.shift);
  rep.factorisations += ws.kkt.factorisations() - before;
  ++rep.iterations;
  f.set_positions(X);
  return ok;
}

}  // namespace

void predict_pose(Film& f, const Vec3& centre, const Mat3& R, const SolverOptions& o, detail::SolveWorkspace& ws,
                  SolveReport& rep) {
  detail::Stopwatch sw(rep.timings.predictor);
  const double move = contact_displacement(f, centre, R);
  if (!(move > 0.0) || !f.attached()) {
    f.set_object_pose(centre, R);
    ws.film_moved();
    return;
  }
  const Vec3 c0 = f.object().centre();
  const Mat3 R0 = f.object().rotation();
  if (!ws.have_eval) ws.eval = detail::evaluate_counted(f, rep);
  // The model's Hessian: the film's last factorisation where there is one (its directions are the
  // normals where it was made), else one at the film as it stands.
  const Film::Linearisation& lin = f.linearisation();
  const bool inherit = o.predictor.reuse_factorisation && !lin.empty() && lin.points.rows() == f.n_vertices();
  const RowMatX3d normals = inherit ? f.vertex_normals_at(lin.points) : f.vertex_normals();
  const ReducedModel m0 = reduce_along(f, ws.eval, newton_directions(f, normals));
  const double mu = m0.mu_ls;
  bool ok = true;
  if (!inherit) {
    ws.hessian.assemble(f, ws.eval, m0.D, mu);
    const int before = ws.kkt.factorisations();
    ok = ws.kkt.factorise(ws.hessian.matrix(), m0.M, m0.b, o.regularisation, ws.shift);
    rep.factorisations += ws.kkt.factorisations() - before;
    ++rep.iterations;
  } else if (!(lin.token != 0 && ws.kkt.token() == lin.token)) {
    ok = rebuild_linearisation(f, lin, normals, o, ws, rep);
  }
  ws.film_moved();
  if (!ok || ws.kkt.shift() > o.predictor.max_shift) {
    f.set_object_pose(centre, R);
    ws.mu = mu;
    return;
  }
  // The model's change along the move: a small fraction h of it, contact vertices carried.
  const double h = std::min(1.0, o.predictor.fd_displacement / move);
  Vec3 ch;
  Mat3 Rh;
  pose_between(c0, R0, centre, R, h, ch, Rh);
  const RowMatX3d X0 = f.X();
  f.set_object_pose(ch, Rh);
  const FilmEval eh = detail::evaluate_counted(f, rep);
  const ReducedModel mh = reduce_along(f, eh, carried_directions(f, m0.D, Rh * R0.transpose()));
  const VecXd r0 = m0.g - mu * m0.b;
  const VecXd dr = ((mh.g - mu * mh.b) - r0) / h;
  const double dverr = (mh.volume_error - m0.volume_error) / h;
  const KktStep s = kkt_step(ws.kkt, r0 + dr, m0.b, m0.volume_error + dverr);
  // The prediction: the film carried to the new pose, then moved along the carried directions.
  f.set_object_pose(centre, R);
  // Carry from the original positions (not from the difference quotient's pose) for round-off.
  {
    const Mat3 dR = R * R0.transpose();
    for (int v = 0; v < f.n_vertices(); ++v) {
      const Vec3 x0 = X0.row(v).transpose();
      f.set_position(Vertex(v), f.tag(Vertex(v)) == VertexTag::Object ? f.object().project(centre + dR * (x0 - c0)) : x0);
    }
  }
  const RowMatX3d carried = f.X();
  displace(f, carried, carried_directions(f, m0.D, R * R0.transpose()), s.t);
  ws.mu = mu + s.dmu;
  ws.first_order = f.X();
  ws.mu_first = ws.mu;
  ws.dcentre = centre - c0;
  ws.drotation = rotation_vector(R * R0.transpose());
  if (o.predictor.second_order) add_path_term(f, ws, R * R0.transpose(), o.predictor.min_alignment);
  ws.reuse_left = o.predictor.corrector_reuses ? o.reuse_steps : 0;
  ws.last_residual = std::numeric_limits<double>::infinity();
  ++rep.predictor_steps;
}

}  // namespace sqfilm
