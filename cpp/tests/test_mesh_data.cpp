// Per-element data follows the mesh: new slots on split, values carried through collapse and
// compress, attachment through moves and copies.
#include <catch2/catch.hpp>

#include "fixtures.hpp"
#include "sqfilm/mesh/mesh_data.hpp"

using namespace sqfilm;

namespace {
Halfedge he(const HalfedgeMesh& m, int a, int b) {
  const Halfedge h = m.find_halfedge(Vertex(a), Vertex(b));
  REQUIRE(h.is_valid());
  return h;
}
}  // namespace

TEST_CASE("data grows with a split and keeps the values of the old elements", "[mesh_data]") {
  const fixtures::Arrays a = fixtures::annulus(2, 8, 3);
  HalfedgeMesh m = a.mesh();
  VertexPositions X(m, a.X);
  VertexData<int> id(m, -1);
  for (Vertex v : m.vertices()) id[v] = v.idx();
  FaceData<double> area(m, -1.0);
  EdgeData<char> mark(m, 0);
  const Vertex v = m.split_edge(he(m, 8, 16));
  REQUIRE_NOTHROW(m.validate());
  CHECK(X.size() == 25);
  CHECK(id.size() == 25);
  CHECK(area.size() == 34);
  CHECK(mark.size() == 59);
  CHECK(id[v] == -1);  // the default value
  CHECK(std::isnan(X[v].x()));  // a new point is unset until the operation's caller sets it
  for (int i = 0; i < 24; ++i) {
    CHECK(id[Vertex(i)] == i);
    CHECK(X[Vertex(i)] == Vec3(a.X.row(i).transpose()));
  }
  // New vertices leave spare rows: the dense view waits for compress().
  CHECK_THROWS_AS(X.dense(), Error);
  X.set(v, 0.5 * (X[Vertex(8)] + X[Vertex(16)]));
  m.compress();
  REQUIRE(X.dense().rows() == 25);
  CHECK(X.dense().row(24) == (0.5 * (a.X.row(8) + a.X.row(16))));
}

TEST_CASE("compress carries every survivor's data to its new index", "[mesh_data]") {
  const fixtures::Arrays a = fixtures::annulus(10, 12, 4);
  HalfedgeMesh m = a.mesh();
  VertexPositions X(m, a.X);
  VertexData<int> id(m, -1);
  VertexData<VertexTag> tags(m, std::vector<VertexTag>(a.tags));
  for (Vertex v : m.vertices()) id[v] = v.idx();
  // Collapse every other interior radial edge of the middle rings.
  int collapses = 0;
  for (int i = 0; i < 12; i += 2) {
    const Halfedge h = he(m, 12 + i, 24 + i);
    if (!m.collapse_ok(h)) continue;
    m.collapse_edge(h);
    ++collapses;
    REQUIRE_NOTHROW(m.validate());
  }
  REQUIRE(collapses == 6);
  CHECK_THROWS_AS(X.dense(), Error);  // tombstones: not yet a dense array of live vertices
  const std::vector<int> vmap = m.compress();
  REQUIRE_NOTHROW(m.validate());
  REQUIRE(X.dense().rows() == 48 - 6);
  REQUIRE(id.size() == 42);
  int survivors = 0;
  for (int old = 0; old < 48; ++old) {
    if (vmap[old] < 0) continue;
    ++survivors;
    const Vertex v(vmap[old]);
    CHECK(id[v] == old);
    CHECK(tags[v] == a.tags[old]);
    CHECK(X.dense().row(v.idx()) == a.X.row(old));
  }
  CHECK(survivors == 42);
}

TEST_CASE("attachment: a moved mesh takes its data along, a copy takes none", "[mesh_data]") {
  HalfedgeMesh m = fixtures::disk(6, 2).mesh();
  VertexData<int> id(m, 7);
  REQUIRE(id.mesh() == &m);
  HalfedgeMesh moved(std::move(m));
  CHECK(id.mesh() == &moved);
  moved.split_edge(HalfedgeMesh::halfedge(Edge(0)));
  CHECK(id.size() == static_cast<size_t>(moved.n_vertices_capacity()));

  HalfedgeMesh copy = moved;
  CHECK(id.mesh() == &moved);
  copy.split_edge(HalfedgeMesh::halfedge(Edge(1)));
  CHECK(id.size() == static_cast<size_t>(moved.n_vertices_capacity()));  // untouched by the copy
  VertexData<int> id_of_copy(copy, 0);
  CHECK(id_of_copy.size() == static_cast<size_t>(copy.n_vertices_capacity()));

  // Moving the container moves its attachment; the source is left detached.
  VertexData<int> id2(std::move(id));
  CHECK(id2.mesh() == &moved);
  CHECK(!id.attached());
  moved.split_edge(HalfedgeMesh::halfedge(Edge(2)));
  CHECK(id2.size() == static_cast<size_t>(moved.n_vertices_capacity()));
}

TEST_CASE("data outliving its mesh, or a mesh assigned over, is detached and keeps its values", "[mesh_data]") {
  auto m = std::make_unique<HalfedgeMesh>(fixtures::disk(6, 2).mesh());
  VertexData<int> id(*m, 3);
  const size_t n = id.size();
  m.reset();
  CHECK(!id.attached());
  CHECK(id.size() == n);
  CHECK(id[Vertex(0)] == 3);

  HalfedgeMesh a = fixtures::disk(6, 2).mesh();
  VertexData<int> on_a(a, 1);
  a = fixtures::disk(5, 2).mesh();
  CHECK(!on_a.attached());
}
