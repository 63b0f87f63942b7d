// Film invariants: the derived arrays (faces, loops, wall edges) in step with the mesh after every
// topology edit, boundary vertices on their surfaces after the upkeep, copies independent.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>

#include "fixtures.hpp"
#include "sqfilm/film/initial_mesh.hpp"
#include "sqfilm/film/neck.hpp"
#include "sqfilm/film/upkeep.hpp"
#include "sqfilm/solver/minimizer.hpp"

using namespace sqfilm;

namespace {

// The film's derived arrays, rebuilt from scratch from its mesh and tags.
void check_in_step(const Film& f) {
  const HalfedgeMesh& m = f.mesh();
  REQUIRE(m.is_compact());
  REQUIRE(f.X().rows() == m.n_vertices());
  REQUIRE(f.faces() == m.to_face_array());
  size_t object = 0, wall = 0;
  for (Vertex v : m.vertices()) {
    object += f.tag(v) == VertexTag::Object;
    wall += f.tag(v) == VertexTag::Wall;
  }
  REQUIRE(f.object_loop().size() == object);
  REQUIRE(f.wall_loop().size() == wall);
  for (int v : f.object_loop()) REQUIRE(f.tag(Vertex(v)) == VertexTag::Object);
  for (int v : f.wall_loop()) REQUIRE(f.tag(Vertex(v)) == VertexTag::Wall);
  REQUIRE(f.wall_edges().rows() == static_cast<Eigen::Index>(wall));
  for (Eigen::Index k = 0; k < f.wall_edges().rows(); ++k)
    REQUIRE(m.find_halfedge(Vertex(f.wall_edges()(k, 0)), Vertex(f.wall_edges()(k, 1))).is_valid());
}

int euler(const HalfedgeMesh& m) { return m.n_vertices() - m.n_edges() + m.n_faces(); }

}  // namespace

TEST_CASE("a film built from the fixtures is valid and in step", "[film]") {
  for (int lam : {2, 10}) {
    const Film f = fixtures::attached_film(lam, 24, 6);
    REQUIRE_NOTHROW(f.validate(1e-14));
    check_in_step(f);
    CHECK(f.attached());
    CHECK(f.object_loop().size() == 24);
    CHECK(f.wall_loop().size() == 24);
  }
  const Film d = fixtures::free_film(12, 4);
  REQUIRE_NOTHROW(d.validate(1e-14));
  check_in_step(d);
  CHECK(!d.attached());
}

TEST_CASE("a film's narrowest neck: the loop of a film that widens from it, the waist of an hourglass", "[film][neck]") {
  const int N = 24;
  const double chord = 2.0 * std::sin(M_PI / N);  // a ring polygon is N chord r long
  // The flat annulus around the sphere widens from its contact loop (radius 1) to the wall.
  const Film f = fixtures::attached_film(2, N, 6);
  const Neck flat = narrowest_neck(f);
  CHECK(flat.length == Approx(N * chord).epsilon(1e-12));
  CHECK(flat.level == 0.0);
  // The same rings lifted and drawn in to an hourglass: every vertex of ring k lies at the same
  // edge distance from the loop (the meridian edges are the shortest way up), so the level curves
  // through the rings are the ring polygons, and the neck is the narrowest, at its meridian distance.
  fixtures::Arrays a = fixtures::annulus(2, N, 6);
  const double radius[6] = {1.0, 0.7, 0.4, 0.7, 1.5, 4.0};
  for (int k = 0; k < 6; ++k)
    for (int i = 0; i < N; ++i) {
      const Vec3 d = fixtures::direction(i, N);
      a.X.row(k * N + i) << radius[k] * d.x(), radius[k] * d.y(), fixtures::kZ + 0.5 * k;
    }
  std::vector<int> loop, wall;
  for (int i = 0; i < N; ++i) {
    loop.push_back(i);
    wall.push_back(5 * N + i);
  }
  const Neck waist = narrowest_neck(a.X, a.F, loop, wall);
  CHECK(waist.length == Approx(N * chord * 0.4).epsilon(1e-12));
  CHECK(waist.level == Approx(std::hypot(0.3, 0.5) * 2).epsilon(1e-12));
  // Below the waist as the other boundary: only the levels under it count.
  std::vector<int> ring1;
  for (int i = 0; i < N; ++i) ring1.push_back(N + i);
  CHECK(narrowest_neck(a.X, a.F, loop, ring1).length == Approx(N * chord * 0.7).epsilon(1e-12));
  CHECK_THROWS_AS(narrowest_neck(a.X, a.F, {6 * N}, wall), Error);
}

TEST_CASE("the upkeep keeps boundary vertices on their surfaces and the film in step", "[film][upkeep]") {
  // The coarse fixtures (rings 0.75 apart, N = 16: wall edges 1.57 long) are far from the sizing
  // (edge_near 0.3 at the object, at most 0.6): the upkeep splits many edges.
  // Every boundary vertex must end on its exact surface (validate's tolerance 1e-12 of the
  // surface's size: projections are exact to round-off) and the topology must be kept.
  for (int lam : {2, 10}) {
    Film f = fixtures::attached_film(lam, 16, 5);
    const UpkeepReport rep = upkeep(f, UpkeepOptions());
    CHECK(rep.splits > 50);
    REQUIRE_NOTHROW(f.validate(1e-12));
    check_in_step(f);
    CHECK(euler(f.mesh()) == 0);
    CHECK(f.mesh().boundary_loops().size() == 2);
    // A second upkeep on the refined film has less to do but keeps every invariant too.
    const UpkeepReport again = upkeep(f, UpkeepOptions());
    CHECK(again.splits < rep.splits);
    REQUIRE_NOTHROW(f.validate(1e-12));
    check_in_step(f);
  }
}

TEST_CASE("an equilibrated CGAL film passes every check after its last upkeep", "[film][upkeep]") {
  // The initial attached film of the cube (lam = 10) at z0 = 4.5 with edge 0.16, equilibrated with
  // the default options (upkeep between Newton sweeps): valid, boundary on its surfaces to 1e-12.
  const Cylinder wall{4.0, 10.0};
  const SuperQuadric obj(10, 1.0, Vec3(0.0, 0.0, 4.5), Mat3::Identity());
  Film f = make_attached_film(wall, obj, 5.0, fixtures::target_volume(obj), Sizing{0.16, 0.4, 0.3});
  REQUIRE_NOTHROW(f.validate(1e-12));
  CHECK(euler(f.mesh()) == 0);
  const SolveReport rep = equilibrate(f, SolverOptions());
  CHECK(rep.status == SolveStatus::Converged);
  REQUIRE_NOTHROW(f.validate(1e-12));
  check_in_step(f);
  const Film closed = close_contact_hole(f);
  REQUIRE_NOTHROW(closed.validate(1e-12));
  check_in_step(closed);
  CHECK(euler(closed.mesh()) == 1);
  CHECK(closed.n_vertices() == f.n_vertices() + 1);
}

TEST_CASE("edit_topology rebuilds the derived arrays, also when the edit throws", "[film]") {
  Film f = fixtures::attached_film(2, 12, 3);
  const int v0 = f.n_vertices();
  f.edit_topology([](Film::TopologyEdit& e) {
    const Halfedge h = e.mesh.find_halfedge(Vertex(12), Vertex(24));
    REQUIRE(h.is_valid());
    const Vec3 mid = 0.5 * (e.X[Vertex(12)] + e.X[Vertex(24)]);
    const Vertex v = e.mesh.split_edge(h);
    e.X.set(v, mid);
    e.tags[v] = VertexTag::Interior;
  });
  CHECK(f.n_vertices() == v0 + 1);
  REQUIRE_NOTHROW(f.validate(1e-14));
  check_in_step(f);

  const int v1 = f.n_vertices();
  CHECK_THROWS_AS(f.edit_topology([](Film::TopologyEdit& e) {
    const Halfedge h = e.mesh.find_halfedge(Vertex(13), Vertex(25));
    const Vertex v = e.mesh.split_edge(h);
    e.X.set(v, 0.5 * (e.X[Vertex(13)] + e.X[Vertex(25)]));
    e.tags[v] = VertexTag::Interior;
    throw Error("interrupted edit");
  }), Error);
  CHECK(f.n_vertices() == v1 + 1);  // the split happened before the throw; the film follows it
  REQUIRE_NOTHROW(f.validate(1e-14));
  check_in_step(f);
}

TEST_CASE("a film copy is independent of the original", "[film]") {
  const Film f = fixtures::attached_film(10, 16, 4);
  Film g = f;
  upkeep(g, UpkeepOptions());
  REQUIRE(g.n_vertices() != f.n_vertices());
  REQUIRE_NOTHROW(f.validate(1e-14));
  REQUIRE_NOTHROW(g.validate(1e-12));
  check_in_step(f);
  check_in_step(g);
  Film h = fixtures::free_film(6, 2);
  h = g;  // copy assignment onto a film with data of its own
  REQUIRE(h.n_vertices() == g.n_vertices());
  upkeep(h, UpkeepOptions());
  REQUIRE_NOTHROW(g.validate(1e-12));
  REQUIRE_NOTHROW(h.validate(1e-12));
  check_in_step(h);
  check_in_step(g);
}

TEST_CASE("set_positions refuses a wrong number of rows", "[film]") {
  Film f = fixtures::free_film(6, 2);
  CHECK_THROWS_AS(f.set_positions(RowMatX3d::Zero(f.n_vertices() + 1, 3)), Error);
  RowMatX3d X = f.X();
  X.col(2).array() += 0.25;
  f.set_positions(X);
  CHECK(f.X() == X);
}

namespace {

// Interior edges whose two ends lie on different boundary loops: the film pinched to nothing
// between the object and the wall there.
int pinches(const Film& f) {
  int n = 0;
  for (Edge e : f.mesh().edges()) {
    const Halfedge h = HalfedgeMesh::halfedge(e);
    const VertexTag a = f.tag(f.mesh().tail(h)), b = f.tag(f.mesh().head(h));
    n += !f.mesh().is_boundary(e) && a != VertexTag::Interior && b != VertexTag::Interior && a != b;
  }
  return n;
}

}  // namespace

TEST_CASE("the upkeep never pinches the film between an object and a wall closer than an edge", "[film][upkeep]") {
  // The sphere (r_s = 1) in a tube of radius 1.05: the film is an annulus 0.05 wide, three rings
  // (object, interior, wall) of N = 24 vertices, its radial edges 0.025 long against a target
  // edge of 0.16. Collapsing an interior vertex onto the object or the wall would join the two
  // loops by an edge; splitting that edge would bring the vertex back at the next upkeep, and so
  // on (the solver then never gets a mesh the upkeep leaves alone). Every upkeep must keep the
  // loops apart.
  const double rc = 1.05;
  const int N = 24;
  const SuperQuadric sq(2, 1.0, Vec3(0.0, 0.0, 5.0), Mat3::Identity());
  RowMatX3d X(3 * N, 3);
  std::vector<VertexTag> tags(3 * N, VertexTag::Interior);
  for (int i = 0; i < N; ++i)
    for (int k = 0; k < 3; ++k) {
      X.row(k * N + i) = (Vec3(0.0, 0.0, 5.0) + (1.0 + 0.5 * k * (rc - 1.0)) * fixtures::direction(i, N)).transpose();
      tags[k * N + i] = k == 0 ? VertexTag::Object : k == 2 ? VertexTag::Wall : VertexTag::Interior;
    }
  std::vector<std::array<int, 3>> faces;
  fixtures::band(faces, 0, N, N);
  fixtures::band(faces, N, 2 * N, N);
  const Cylinder wall{rc, 10.0};
  const double volume = 0.5 * (M_PI * rc * rc * 10.0 - sq.volume());
  Film f(HalfedgeMesh(fixtures::face_array(faces), 3 * N), X, tags, wall, sq, volume, Sizing{0.16, 0.4, 0.3});
  REQUIRE(pinches(f) == 0);
  for (int pass = 0; pass < 4; ++pass) {
    upkeep(f, UpkeepOptions());
    REQUIRE_NOTHROW(f.validate(1e-12));
    check_in_step(f);
    CHECK(pinches(f) == 0);
  }
}

TEST_CASE("the path term follows the mesh through an upkeep, the linearisation does not", "[film][upkeep]") {
  // A smooth field over the coarse fixture (it splits many edges): every vertex ends with a row,
  // each new row a mean of neighbours' (so inside the old rows' range, component by component),
  // and the linearisation, a point of the old connectivity, is gone.
  Film f = fixtures::attached_film(10, 16, 5);
  const int n0 = f.n_vertices();
  Film::PathTerm term;
  term.correction.resize(n0, 3);
  for (int v = 0; v < n0; ++v) {
    const Vec3 x = f.X().row(v).transpose();
    term.correction.row(v) = Vec3(1e-3 * x.z(), 2e-3 * x.x(), -1e-3 * x.y()).transpose();
  }
  term.dmu = 1e-4;
  term.dcentre = Vec3(0.0, 0.0, -0.01);
  f.set_path_term(term);
  Film::Linearisation lin;
  lin.points = f.X();
  lin.mu = 0.1;
  f.set_linearisation(lin);
  REQUIRE_THROWS_AS(f.set_linearisation(Film::Linearisation{RowMatX3d::Zero(n0 - 1, 3), 0.0, 0.0, 0}), Error);
  REQUIRE_THROWS_AS(f.set_linearisation(Film::Linearisation{f.X(), 0.0, -1.0, 0}), Error);
  const UpkeepReport rep = upkeep(f, UpkeepOptions());
  REQUIRE(rep.splits > 50);
  const Film::PathTerm& after = f.path_term();
  REQUIRE(after.correction.rows() == f.n_vertices());
  CHECK(after.correction.allFinite());
  const Eigen::RowVector3d lo = term.correction.colwise().minCoeff(), hi = term.correction.colwise().maxCoeff();
  for (int v = 0; v < f.n_vertices(); ++v)
    for (int k = 0; k < 3; ++k) {
      CHECK(after.correction(v, k) >= lo[k]);
      CHECK(after.correction(v, k) <= hi[k]);
    }
  CHECK(after.dmu == term.dmu);
  CHECK(after.dcentre == term.dcentre);
  CHECK(f.linearisation().empty());
}

TEST_CASE("a factorisation rebuilt at its known shift solves as the original", "[solver]") {
  // The tridiagonal (2 + eps, -1) matrix with a lumped mass: factorise finds its shift, the
  // rebuild at that shift gives the same solve to the last bit, under a new token.
  const int n = 40;
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < n; ++i) {
    t.emplace_back(i, i, 2.1);
    if (i + 1 < n) {
      t.emplace_back(i, i + 1, -1.0);
      t.emplace_back(i + 1, i, -1.0);
    }
  }
  SpMat H(n, n);
  H.setFromTriplets(t.begin(), t.end());
  const VecXd M = VecXd::Constant(n, 0.5), b = VecXd::LinSpaced(n, 1.0, 2.0), y = VecXd::LinSpaced(n, -1.0, 1.0);
  const RegularisationOptions o;
  KktFactorisation a, c;
  double remembered = 0.0;
  REQUIRE(a.factorise(H, M, b, o, remembered));
  REQUIRE(c.factorise_with_shift(H, M, b, o, a.shift()));
  CHECK(a.token() != 0);
  CHECK(c.token() != 0);
  CHECK(a.token() != c.token());
  const VecXd ya = a.solve(y), yc = c.solve(y);
  CHECK((ya - yc).cwiseAbs().maxCoeff() == 0.0);
  a.invalidate();
  CHECK(a.token() == 0);
}

TEST_CASE("equiangulation tests again only the edges a flip can have changed, and misses none", "[film][upkeep]") {
  // The coarse fixture refined without flips or averaging, its interior vertices then jittered in
  // the plane: many edges to flip, in chains.  Flipping until a pass flips nothing, then once more
  // with every edge tested afresh, must find nothing left: an edge whose test a flip changed and
  // that was not tested again would be flipped by the second call.
  Film f = fixtures::attached_film(10, 16, 5);
  UpkeepOptions refine;
  refine.flip = false;
  refine.collapse = false;
  refine.smooth_passes = 0;
  REQUIRE(upkeep(f, refine).splits > 50);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  RowMatX3d X = f.X();
  for (int v = 0; v < f.n_vertices(); ++v)
    if (f.tag(Vertex(v)) == VertexTag::Interior) {
      X(v, 0) += u(rng);
      X(v, 1) += u(rng);
    }
  f.set_positions(X);
  const int flips = equiangulate(f, 1000);
  CHECK(flips > 20);
  CHECK(equiangulate(f, 1) == 0);
  REQUIRE_NOTHROW(f.validate(1e-12));
  check_in_step(f);
}

TEST_CASE("the upkeep refuses a needle bound below 0 or from 60 degrees on and a negative needle chord ratio", "[film][upkeep]") {
  // Every triangle has an angle of at most 60 degrees: from 60 on every loop chord opposite its
  // face's smallest angle would count as a needle's base.
  Film f = fixtures::attached_film(2, 16, 5);
  for (double bad : {-1.0, 60.0, 90.0, std::nan("")}) {
    UpkeepOptions o;
    o.needle_angle_deg = bad;
    CHECK_THROWS_AS(upkeep(f, o), Error);
  }
  for (double bad : {-0.1, std::nan(""), std::numeric_limits<double>::infinity()}) {
    UpkeepOptions o;
    o.needle_chord_ratio = bad;
    CHECK_THROWS_AS(upkeep(f, o), Error);
  }
  UpkeepOptions off;
  off.needle_angle_deg = 0.0;
  CHECK_NOTHROW(upkeep(f, off));
}

TEST_CASE("the solver refuses a curvature slack below 1 or not finite", "[solver][upkeep]") {
  // Below 1 the mesh would ask for upkeep at edges the upkeep leaves as they are, at every solve.
  const Cylinder wall{4.0, 10.0};
  const SuperQuadric obj(10, 1.0, Vec3(0.0, 0.0, 4.5), Mat3::Identity());
  Sizing sizing{0.16, 0.4, 0.3};
  sizing.curvature_angle = 0.15;
  const Film f0 = make_attached_film(wall, obj, 5.0, fixtures::target_volume(obj), sizing);
  for (double bad : {0.99, 0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()})
    for (bool upkeep : {true, false}) {
      Film f = f0;
      SolverOptions o;
      o.upkeep = upkeep;
      o.upkeep_policy.curvature_slack = bad;
      CHECK_THROWS_AS(equilibrate(f, o), Error);
      CHECK_THROWS_AS(equilibrate_at(f, obj.centre(), obj.rotation(), o), Error);
    }
  Film f = f0;
  SolverOptions o;
  o.upkeep_policy.curvature_slack = 1.0;
  CHECK(equilibrate(f, o).status == SolveStatus::Converged);
}
