// The half-edge mesh on the procedural fixtures: exact element counts, and validate() after every
// split, flip and collapse, including the special cases of collapse_edge and the refusals of
// flip_ok and collapse_ok.
#include <algorithm>
#include <random>
#include <set>
#include <type_traits>

#include <catch2/catch.hpp>

#include "fixtures.hpp"
#include "sqfilm/mesh/mesh_data.hpp"

using namespace sqfilm;
using fixtures::Arrays;

namespace {

int euler(const HalfedgeMesh& m) { return m.n_vertices() - m.n_edges() + m.n_faces(); }

std::vector<int> loop_lengths(const HalfedgeMesh& m) {
  std::vector<int> n;
  for (const auto& loop : m.boundary_loops()) n.push_back(static_cast<int>(loop.size()));
  std::sort(n.begin(), n.end());
  return n;
}

struct Counts {
  int V, E, F;
};
Counts counts(const HalfedgeMesh& m) { return {m.n_vertices(), m.n_edges(), m.n_faces()}; }

// The halfedge from a to b, which the test requires to exist.
Halfedge he(const HalfedgeMesh& m, int a, int b) {
  const Halfedge h = m.find_halfedge(Vertex(a), Vertex(b));
  REQUIRE(h.is_valid());
  return h;
}

// An edge whose faces' opposite vertices are already joined elsewhere, found by brute force.
bool flip_would_duplicate(const HalfedgeMesh& m, Edge e) {
  const Halfedge h = HalfedgeMesh::halfedge(e, 0), t = HalfedgeMesh::halfedge(e, 1);
  const Vertex c = m.tail(m.prev(h)), d = m.tail(m.prev(t));
  for (Edge g : m.edges()) {
    const Halfedge k = HalfedgeMesh::halfedge(g);
    if ((m.tail(k) == c && m.head(k) == d) || (m.tail(k) == d && m.head(k) == c)) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("handles of different kinds do not convert into each other or from int", "[handles]") {
  // A compile-time fact, checked where the build runs the tests: flip_ok(Edge) cannot be given a
  // halfedge, collapse_ok(Halfedge) cannot be given an edge, and no handle is made from an int
  // without saying so.
  STATIC_REQUIRE(!std::is_convertible<int, Vertex>::value);
  STATIC_REQUIRE(!std::is_convertible<int, Halfedge>::value);
  STATIC_REQUIRE(!std::is_convertible<Edge, Halfedge>::value);
  STATIC_REQUIRE(!std::is_convertible<Halfedge, Edge>::value);
  STATIC_REQUIRE(!std::is_convertible<Vertex, Face>::value);
  STATIC_REQUIRE(sizeof(Vertex) == sizeof(int));
  REQUIRE(!Vertex().is_valid());
  REQUIRE(HalfedgeMesh::twin(Halfedge(6)) == Halfedge(7));
  REQUIRE(HalfedgeMesh::edge(Halfedge(7)) == Edge(3));
  REQUIRE(HalfedgeMesh::halfedge(Edge(3), 1) == Halfedge(7));
}

TEST_CASE("the disk in the tube has the counts of its construction", "[fixtures]") {
  // N = 12 rings of K = 4: V = 1 + 48 = 49, E = 12 (3 * 4 - 1) = 132, F = 12 (2 * 4 - 1) = 84.
  const HalfedgeMesh m = fixtures::disk(12, 4).mesh();
  REQUIRE_NOTHROW(m.validate());
  CHECK(m.n_vertices() == 49);
  CHECK(m.n_edges() == 132);
  CHECK(m.n_faces() == 84);
  CHECK(euler(m) == 1);
  CHECK(loop_lengths(m) == std::vector<int>{12});
  CHECK(m.degree(Vertex(0)) == 12);  // the centre
  CHECK(m.degree(Vertex(1)) == 5);  // first ring: the centre, two ring and two outer neighbours
  CHECK(m.degree(Vertex(13)) == 6);  // a ring between two bands
  CHECK(m.is_compact());
}

TEST_CASE("the annulus around a sphere has the counts of its construction", "[fixtures]") {
  // N = 16, K = 5: V = 80, E = 16 (3 * 5 - 2) = 208, F = 2 * 16 * 4 = 128.
  const Arrays a = fixtures::annulus(2, 16, 5);
  const HalfedgeMesh m = a.mesh();
  REQUIRE_NOTHROW(m.validate());
  CHECK(m.n_vertices() == 80);
  CHECK(m.n_edges() == 208);
  CHECK(m.n_faces() == 128);
  CHECK(euler(m) == 0);
  CHECK(loop_lengths(m) == std::vector<int>{16, 16});
  // The inner loop lies on the unit sphere about (0, 0, 5) to round-off.
  for (int i = 0; i < 16; ++i) CHECK(std::abs(fixtures::object(2).level(a.X.row(i).transpose())) < 1e-15);
}

TEST_CASE("the annulus around a cube (lam = 10) has the counts of its construction", "[fixtures]") {
  // N = 24, K = 6: V = 144, E = 24 (3 * 6 - 2) = 384, F = 2 * 24 * 5 = 240.
  const Arrays a = fixtures::annulus(10, 24, 6);
  const HalfedgeMesh m = a.mesh();
  REQUIRE_NOTHROW(m.validate());
  CHECK(m.n_vertices() == 144);
  CHECK(m.n_edges() == 384);
  CHECK(m.n_faces() == 240);
  CHECK(euler(m) == 0);
  CHECK(loop_lengths(m) == std::vector<int>{24, 24});
  for (int i = 0; i < 24; ++i) CHECK(std::abs(fixtures::object(10).level(a.X.row(i).transpose())) < 1e-14);
}

TEST_CASE("splitting an interior edge adds one vertex, three edges and two faces", "[split]") {
  HalfedgeMesh m = fixtures::annulus(2, 8, 3).mesh();  // V 24, E 56, F 32
  const Halfedge h = he(m, 8, 16);  // a radial edge between the middle ring and the wall
  REQUIRE(!m.is_boundary(HalfedgeMesh::edge(h)));
  const Vertex v = m.split_edge(h);
  REQUIRE_NOTHROW(m.validate());
  CHECK(v == Vertex(24));
  CHECK(counts(m).V == 25);
  CHECK(counts(m).E == 59);
  CHECK(counts(m).F == 34);
  CHECK(euler(m) == 0);
  CHECK(m.degree(v) == 4);
  CHECK(!m.is_boundary(v));
  CHECK(m.tail(h) == Vertex(8));
  CHECK(m.head(h) == v);  // h keeps its tail and now ends at the new vertex
  CHECK(m.find_halfedge(v, Vertex(16)).is_valid());
  CHECK(!m.find_halfedge(Vertex(8), Vertex(16)).is_valid());
}

TEST_CASE("splitting a boundary edge adds a boundary vertex and lengthens its loop", "[split]") {
  HalfedgeMesh m = fixtures::annulus(10, 8, 3).mesh();
  const Halfedge h = he(m, 17, 16);  // wall loop, the halfedge on the boundary side
  REQUIRE(m.is_boundary(h));
  const Vertex v = m.split_edge(h);
  REQUIRE_NOTHROW(m.validate());
  CHECK(counts(m).V == 25);
  CHECK(counts(m).E == 58);  // the edge becomes two, plus the one to the opposite vertex
  CHECK(counts(m).F == 33);
  CHECK(euler(m) == 0);
  CHECK(m.is_boundary(v));
  CHECK(m.is_boundary(m.halfedge(v)));  // a boundary vertex points to its boundary halfedge
  CHECK(m.degree(v) == 3);
  CHECK(loop_lengths(m) == std::vector<int>{8, 9});
  // The same edge from its face side splits it the same way.
  HalfedgeMesh m2 = fixtures::annulus(10, 8, 3).mesh();
  m2.split_edge(he(m2, 16, 17));
  REQUIRE_NOTHROW(m2.validate());
  CHECK(loop_lengths(m2) == std::vector<int>{8, 9});
}

TEST_CASE("flipping an interior edge joins the opposite vertices and keeps the counts", "[flip]") {
  HalfedgeMesh m = fixtures::disk(8, 3).mesh();
  const Halfedge h = he(m, 1, 10);  // a diagonal of the band between rings 1 and 2
  const Edge e = HalfedgeMesh::edge(h);
  const Vertex c = m.tail(m.prev(h)), d = m.tail(m.prev(HalfedgeMesh::twin(h)));
  REQUIRE(m.flip_ok(e));
  const Counts before = counts(m);
  m.flip_edge(e);
  REQUIRE_NOTHROW(m.validate());
  CHECK(counts(m).V == before.V);
  CHECK(counts(m).E == before.E);
  CHECK(counts(m).F == before.F);
  const Halfedge g = HalfedgeMesh::halfedge(e);
  CHECK(((m.tail(g) == c && m.head(g) == d) || (m.tail(g) == d && m.head(g) == c)));
  CHECK(!m.find_halfedge(Vertex(1), Vertex(10)).is_valid());
  REQUIRE(m.flip_ok(e));  // and back
  m.flip_edge(e);
  REQUIRE_NOTHROW(m.validate());
}

TEST_CASE("flip_ok refuses boundary edges, degree-3 ends and duplicate edges", "[flip]") {
  // Random flips on a small disk reach every kind of refusal; flip_ok must agree with an
  // independent check of the three rules on every edge tried, and the mesh stays valid.
  HalfedgeMesh m = fixtures::disk(5, 2).mesh();
  std::mt19937 rng(7);
  int refused_boundary = 0, refused_degree = 0, refused_duplicate = 0, flips = 0;
  for (int it = 0; it < 3000; ++it) {
    const Edge e(std::uniform_int_distribution<int>(0, m.n_edges_capacity() - 1)(rng));
    bool expected = true;
    if (m.is_boundary(e)) {
      expected = false;
      ++refused_boundary;
    } else {
      const Halfedge h = HalfedgeMesh::halfedge(e);
      const bool low_degree = m.degree(m.tail(h)) <= 3 || m.degree(m.head(h)) <= 3;
      const bool duplicate = flip_would_duplicate(m, e);
      if (duplicate) ++refused_duplicate;
      else if (low_degree) ++refused_degree;
      expected = !low_degree && !duplicate;
    }
    REQUIRE(m.flip_ok(e) == expected);
    if (expected) {
      m.flip_edge(e);
      ++flips;
      REQUIRE_NOTHROW(m.validate());
      REQUIRE(euler(m) == 1);
    }
  }
  CHECK(flips > 100);
  CHECK(refused_boundary > 0);
  CHECK(refused_degree > 0);
  CHECK(refused_duplicate > 0);
}

TEST_CASE("collapsing an interior edge removes a vertex, three edges and two faces", "[collapse]") {
  HalfedgeMesh m = fixtures::annulus(2, 8, 4).mesh();  // rings 8..15 and 16..23 are interior
  const Halfedge h = he(m, 8, 16);
  REQUIRE(m.collapse_ok(h));
  const Counts before = counts(m);
  m.collapse_edge(h);
  REQUIRE_NOTHROW(m.validate());
  CHECK(counts(m).V == before.V - 1);
  CHECK(counts(m).E == before.E - 3);
  CHECK(counts(m).F == before.F - 2);
  CHECK(euler(m) == 0);
  CHECK(!m.is_alive(Vertex(16)));  // the head goes, the tail stays
  CHECK(m.is_alive(Vertex(8)));
  CHECK(!m.is_compact());
  m.compress();
  REQUIRE_NOTHROW(m.validate());
  CHECK(m.is_compact());
  CHECK(m.n_vertices_capacity() == before.V - 1);
}

TEST_CASE("collapsing a boundary edge along its loop shortens the loop", "[collapse]") {
  HalfedgeMesh m = fixtures::annulus(10, 8, 3).mesh();
  for (const Halfedge h : {he(m, 16, 17), he(m, 17, 16)}) {  // face side and boundary side
    HalfedgeMesh c = m;
    REQUIRE(c.collapse_ok(h));
    const Counts before = counts(c);
    c.collapse_edge(h);
    REQUIRE_NOTHROW(c.validate());
    CHECK(counts(c).V == before.V - 1);
    CHECK(counts(c).E == before.E - 2);
    CHECK(counts(c).F == before.F - 1);
    CHECK(loop_lengths(c) == std::vector<int>{7, 8});
  }
}

TEST_CASE("collapsing onto a degree-3 vertex", "[collapse]") {
  // The disk with N = 3: the centre has degree 3, so both its remaining neighbours of the
  // collapsed spoke share one face and the collapse must relink hp to tn directly.
  const HalfedgeMesh m0 = fixtures::disk(3, 2).mesh();  // V 7, E 15, F 9
  REQUIRE(m0.degree(Vertex(0)) == 3);
  for (const auto& [a, b] : std::vector<std::pair<int, int>>{{1, 0}, {0, 1}}) {
    HalfedgeMesh m = m0;
    const Halfedge h = he(m, a, b);
    REQUIRE(m.collapse_ok(h));
    m.collapse_edge(h);
    REQUIRE_NOTHROW(m.validate());
    CHECK(counts(m).V == 6);
    CHECK(counts(m).E == 12);
    CHECK(counts(m).F == 7);
    CHECK(euler(m) == 1);
  }
}

TEST_CASE("removing a boundary corner of degree 2 (an ear) by a collapse along the boundary", "[collapse]") {
  // A strip of three triangles; vertex 0 has degree 2 and its face (0, 1, 2) has two boundary
  // edges.  Collapsing 0 into a boundary neighbour removes the ear; the boundary halfedge next to
  // the collapsed one is replaced by the face's other edge.
  RowMatX3i F(3, 3);
  F << 0, 1, 2, 1, 3, 2, 2, 3, 4;
  const HalfedgeMesh m0(F, 5);
  REQUIRE_NOTHROW(m0.validate());
  REQUIRE(loop_lengths(m0) == std::vector<int>{5});
  for (const auto& [a, b] : std::vector<std::pair<int, int>>{{1, 0}, {2, 0}}) {
    HalfedgeMesh m = m0;
    const Halfedge h = he(m, a, b);
    REQUIRE(m.collapse_ok(h));
    m.collapse_edge(h);
    REQUIRE_NOTHROW(m.validate());
    CHECK(counts(m).V == 4);
    CHECK(counts(m).E == 5);
    CHECK(counts(m).F == 2);
    CHECK(loop_lengths(m) == std::vector<int>{4});
  }
}

TEST_CASE("collapse_ok refuses what would break the film", "[collapse]") {
  SECTION("a boundary vertex is never pulled inside") {
    const HalfedgeMesh m = fixtures::annulus(2, 8, 3).mesh();
    CHECK(!m.collapse_ok(he(m, 8, 0)));  // head 0 on the object loop, tail 8 interior
    CHECK(m.collapse_ok(he(m, 0, 8)));  // the other way round is fine
  }
  SECTION("an interior edge joining two boundary vertices would pinch the film") {
    const HalfedgeMesh m = fixtures::annulus(2, 8, 2).mesh();  // every radial edge joins the loops
    CHECK(!m.collapse_ok(he(m, 0, 8)));
    CHECK(!m.collapse_ok(he(m, 8, 0)));
  }
  SECTION("the link condition: a common neighbour that is not an opposite vertex") {
    // Rings of 3: the middle-ring vertices 3, 4 and 5 are mutually adjacent, so collapsing 3-4
    // would merge the edges 3-5 and 4-5 into one with three faces.
    const HalfedgeMesh m = fixtures::annulus(2, 3, 3).mesh();
    REQUIRE_NOTHROW(m.validate());
    CHECK(!m.collapse_ok(he(m, 3, 4)));
    CHECK(!m.collapse_ok(he(m, 4, 3)));
  }
  SECTION("an opposite vertex would drop below degree 3") {
    // Disk with N = 3: the ring edge 1-2 has the degree-3 centre as an opposite vertex.
    const HalfedgeMesh m = fixtures::disk(3, 2).mesh();
    CHECK(!m.collapse_ok(he(m, 1, 2)));
  }
  SECTION("an ear is not flattened into a dangling edge") {
    // The interior edge 1-2 of the ear (0, 1, 2) joins two boundary vertices: collapsing it would
    // leave 0 on a dangling edge.
    RowMatX3i F(3, 3);
    F << 0, 1, 2, 1, 3, 2, 2, 3, 4;
    const HalfedgeMesh m(F, 5);
    CHECK(!m.collapse_ok(he(m, 1, 2)));
    CHECK(!m.collapse_ok(he(m, 2, 1)));
  }
  SECTION("a boundary loop keeps at least 3 edges") {
    const HalfedgeMesh m = fixtures::annulus(2, 3, 3).mesh();  // the object loop has 3 edges
    CHECK(!m.collapse_ok(he(m, 0, 1)));
    CHECK(!m.collapse_ok(he(m, 1, 0)));
    RowMatX3i F(1, 3);
    F << 0, 1, 2;
    const HalfedgeMesh tri(F, 3);
    for (int i = 0; i < 3; ++i) CHECK(!tri.collapse_ok(Halfedge(i)));
  }
  SECTION("a dead edge") {
    HalfedgeMesh m = fixtures::annulus(2, 8, 4).mesh();
    const Halfedge h = he(m, 8, 16);
    m.collapse_edge(h);
    CHECK(!m.collapse_ok(h));
    CHECK(!m.flip_ok(HalfedgeMesh::edge(h)));
  }
}

TEST_CASE("random splits, flips and collapses keep the annulus valid", "[mutation]") {
  // 1500 random operations on the cube annulus, each guarded the way the upkeep guards them,
  // validate() after every one, the topology (chi = 0, two loops) kept, compress() now and then.
  HalfedgeMesh m = fixtures::annulus(10, 12, 4).mesh();
  std::mt19937 rng(3);
  int splits = 0, flips = 0, collapses = 0;
  for (int it = 0; it < 1500; ++it) {
    const int op = std::uniform_int_distribution<int>(0, 2)(rng);
    const Halfedge h(std::uniform_int_distribution<int>(0, m.n_halfedges_capacity() - 1)(rng));
    if (!m.is_alive(h)) continue;
    if (op == 0 && m.n_vertices() < 400) {
      m.split_edge(h);
      ++splits;
    } else if (op == 1 && m.flip_ok(HalfedgeMesh::edge(h))) {
      m.flip_edge(HalfedgeMesh::edge(h));
      ++flips;
    } else if (op == 2 && m.collapse_ok(h)) {
      m.collapse_edge(h);
      ++collapses;
    } else {
      continue;
    }
    REQUIRE_NOTHROW(m.validate());
    REQUIRE(euler(m) == 0);
    REQUIRE(m.boundary_loops().size() == 2);
    if (it % 100 == 0) {
      m.compress();
      REQUIRE_NOTHROW(m.validate());
    }
  }
  CHECK(splits > 100);
  CHECK(flips > 100);
  CHECK(collapses > 100);
}
