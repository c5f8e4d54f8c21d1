// tx_cc_openmesh.cpp -- the Catmull-Clark scheme's zero-detail synthesis (lift_refineZero) against
// OpenMesh's CatmullClarkT, one step at a time from the same coarse positions, on generated base meshes
// and CGAL OFF meshes (extracted from /usr/share/doc/libcgal-dev/data.tar.gz when present).
// Compared at every fine vertex except interior valence-3 vertices (our averaging rule there) and
// boundary vertices (OpenMesh uses (v + 2 midpoints)/3, we use the cubic B-spline rule (6v+vl+vr)/8).
// OpenMesh appends new vertices in its own edge/face order: the correspondence is rebuilt from topology.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/CatmullClarkT.hh>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

extern "C" {
#include "lift.h"
#include "mesh_hier.h"
#include "test.h"
}

struct DoubleTraits : public OpenMesh::DefaultTraits {
  typedef OpenMesh::Vec3d Point;  // double precision, so the comparison can be tight
};
typedef OpenMesh::PolyMesh_ArrayKernelT<DoubleTraits> OMesh;

struct Base {
  std::string name;
  std::vector<double> pos;
  std::vector<uint32_t> start, idx;
};

static void addFace(Base &b, std::initializer_list<uint32_t> c) {
  if (b.start.empty()) b.start.push_back(0);
  for (uint32_t x : c) b.idx.push_back(x);
  b.start.push_back((uint32_t)b.idx.size());
}

static Base bipyramid(int n) {
  Base b;
  b.name = "bipyramid" + std::to_string(n);
  for (int i = 0; i < n; i++) {
    double a = 2 * M_PI * i / n;
    b.pos.insert(b.pos.end(), {std::cos(a), std::sin(a), 0.1 * (i % 3)});
  }
  b.pos.insert(b.pos.end(), {0, 0, 1.3, 0.1, 0, -1.1});
  for (int i = 0; i < n; i++) {
    addFace(b, {(uint32_t)i, (uint32_t)((i + 1) % n), (uint32_t)n});
    addFace(b, {(uint32_t)((i + 1) % n), (uint32_t)i, (uint32_t)n + 1});
  }
  return b;
}

static Base prism(int n) {
  Base b;
  b.name = "prism" + std::to_string(n);
  for (int s = 0; s < 2; s++)
    for (int i = 0; i < n; i++) {
      double a = 2 * M_PI * i / n;
      b.pos.insert(b.pos.end(), {std::cos(a) * (1 + 0.1 * s), std::sin(a), s ? 1.0 : -1.0});
    }
  b.start.push_back(0);
  for (int i = 0; i < n; i++) b.idx.push_back((uint32_t)(n - 1 - i));
  b.start.push_back((uint32_t)b.idx.size());
  for (int i = 0; i < n; i++) b.idx.push_back((uint32_t)(n + i));
  b.start.push_back((uint32_t)b.idx.size());
  for (int i = 0; i < n; i++)
    addFace(b, {(uint32_t)i, (uint32_t)((i + 1) % n), (uint32_t)(n + (i + 1) % n), (uint32_t)(n + i)});
  return b;
}

static Base openGrid(int a, int c) {
  Base b;
  b.name = "open grid";
  for (int i = 0; i <= a; i++)
    for (int j = 0; j <= c; j++) b.pos.insert(b.pos.end(), {(double)i, (double)j, 0.1 * ((i * 7 + j * 3) % 5)});
  for (int i = 0; i < a; i++)
    for (int j = 0; j < c; j++)
      addFace(b, {(uint32_t)(i * (c + 1) + j), (uint32_t)((i + 1) * (c + 1) + j), (uint32_t)((i + 1) * (c + 1) + j + 1),
                  (uint32_t)(i * (c + 1) + j + 1)});
  return b;
}

static bool fromOpenMesh(const OMesh &m, Base &b) {
  b.pos.clear(), b.start.assign(1, 0), b.idx.clear();
  for (auto v : m.vertices()) {
    auto p = m.point(v);
    b.pos.insert(b.pos.end(), {(double)p[0], (double)p[1], (double)p[2]});
  }
  for (auto f : m.faces()) {
    for (auto v : m.fv_range(f)) b.idx.push_back((uint32_t)v.idx());
    b.start.push_back((uint32_t)b.idx.size());
  }
  return m.n_faces() > 0;
}

static bool toOpenMesh(OMesh &m, const double *pos, uint32_t nv, const lift_Csr *faces) {
  std::vector<OMesh::VertexHandle> vh(nv);
  for (uint32_t i = 0; i < nv; i++) vh[i] = m.add_vertex(OMesh::Point(0, 0, 0));
  for (uint32_t i = 0; i < nv; i++) m.set_point(vh[i], OMesh::Point(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]));
  for (uint32_t f = 0; f < faces->rows; f++) {
    std::vector<OMesh::VertexHandle> c;
    for (uint32_t j = faces->start[f]; j < faces->start[f + 1]; j++) c.push_back(vh[faces->idx[j]]);
    if (!m.add_face(c).is_valid()) return false;
  }
  return true;
}

// Compare one step; returns the number of compared values, -1 if the meshes could not be matched.
static long compareStep(const lift_Level *lv, const lift_Csr *coarseFaces, const double *coarse, const double *ours,
                        double *maxErr) {
  OMesh m;
  if (!toOpenMesh(m, coarse, lv->nv, coarseFaces)) return -1;
  OpenMesh::Subdivider::Uniform::CatmullClarkT<OMesh> cc;
  cc.attach(m);
  cc(1);
  cc.detach();
  if (m.n_vertices() != lv->nFine) return -1;
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> edge;  // sorted endpoints -> edge-point slot
  for (uint32_t e = 0; e < lv->ne; e++) {
    uint32_t a = lv->edgeVerts[2 * e], b = lv->edgeVerts[2 * e + 1];
    edge[{std::min(a, b), std::max(a, b)}] = lv->nv + e;
  }
  std::vector<uint32_t> slot(m.n_vertices(), LIFT_NONE);
  for (uint32_t i = 0; i < lv->nv; i++) slot[i] = i;  // OpenMesh keeps old vertices' handles
  for (auto v : m.vertices()) {                         // edge points: exactly two old neighbours
    if ((uint32_t)v.idx() < lv->nv) continue;
    std::vector<uint32_t> old;
    for (auto w : m.vv_range(v))
      if ((uint32_t)w.idx() < lv->nv) old.push_back((uint32_t)w.idx());
    if (old.size() == 2) {
      auto it = edge.find({std::min(old[0], old[1]), std::max(old[0], old[1])});
      if (it == edge.end()) return -1;
      slot[v.idx()] = it->second;
    }
  }
  for (auto v : m.vertices()) {  // face points: the face shared by two of their edge points
    if ((uint32_t)v.idx() < lv->nv || slot[v.idx()] != LIFT_NONE) continue;
    std::vector<uint32_t> es;
    for (auto w : m.vv_range(v)) es.push_back(slot[w.idx()]);
    if (es.size() < 2 || es[0] == LIFT_NONE || es[1] == LIFT_NONE) return -1;
    uint32_t e0 = es[0] - lv->nv, e1 = es[1] - lv->nv, face = LIFT_NONE;
    for (int i = 0; i < 2; i++)
      for (int j = 0; j < 2; j++)
        if (lv->edgeFaces[2 * e0 + i] != LIFT_NONE && lv->edgeFaces[2 * e0 + i] == lv->edgeFaces[2 * e1 + j])
          face = lv->edgeFaces[2 * e0 + i];
    if (face == LIFT_NONE) return -1;
    slot[v.idx()] = face;
  }
  long n = 0;
  for (auto v : m.vertices()) {
    uint32_t s = slot[v.idx()];
    if (s == LIFT_NONE) return -1;
    if (s < lv->nv) {
      uint32_t val = lv->vertEdges.start[s + 1] - lv->vertEdges.start[s];
      if (lv->vertBoundary[s] || val == 3) continue;
    }
    auto p = m.point(v);
    for (int c = 0; c < 3; c++) *maxErr = std::fmax(*maxErr, std::fabs(ours[3 * s + c] - (double)p[c])), n++;
  }
  return n;
}

int main() {
  t_Counts tc = {0, 0};
  std::vector<Base> bases = {bipyramid(5), bipyramid(9), prism(3), prism(6), openGrid(3, 2)};
  // CGAL meshes
  const char *tarball = "/usr/share/doc/libcgal-dev/data.tar.gz";
  const char *files[] = {"cube_quad", "cube_poly", "cross_quad", "cube", "octahedron", "icosahedron",
                         "tetrahedron", "pyramid", "blob-closed", "eight", "3torus", "corner_poly"};
  int cgalRead = 0;
  char dir[] = "/tmp/tx_cc_XXXXXX";
  bool haveTar = std::fopen(tarball, "rb") != nullptr;
  if (haveTar && mkdtemp(dir)) {
    std::string cmd = std::string("tar xzf ") + tarball + " -C " + dir;
    for (const char *f : files) cmd += std::string(" data/meshes/") + f + ".off";
    if (std::system((cmd + " 2>/dev/null").c_str()) != 0) std::fprintf(stderr, "note: some CGAL meshes missing\n");
    for (const char *f : files) {
      OMesh m;
      std::string path = std::string(dir) + "/data/meshes/" + f + ".off";
      Base b;
      b.name = f;
      if (OpenMesh::IO::read_mesh(m, path) && fromOpenMesh(m, b)) bases.push_back(b), cgalRead++;
    }
    std::system((std::string("rm -rf ") + dir).c_str());
  } else {
    std::printf("note: %s not found, CGAL meshes skipped\n", tarball);
  }
  int compared = 0;
  long values = 0;
  double worst = 0;
  for (const Base &b : bases) {
    mesh_Hier h;
    mesh_Err err = {{0}};
    uint32_t nv = (uint32_t)(b.pos.size() / 3), nf = (uint32_t)(b.start.size() - 1);
    int L = b.idx.size() > 400 ? 2 : 3;
    if (mesh_buildHier(&h, LIFT_TOPO_QUAD, L, nv, nf, b.start.data(), b.idx.data(), 1u << 22, &err)) {
      std::printf("skip %s: %s\n", b.name.c_str(), err.msg);
      continue;
    }
    std::vector<lift_Scheme> sch(L, LIFT_CATMULL_CLARK);
    lift_Plan *plan = nullptr;
    if (lift_planCreate(&plan, h.lev, L, sch.data())) {
      CHECKF(&tc, 0, "%s: planCreate failed", b.name.c_str());
      mesh_freeHier(&h);
      continue;
    }
    // scale to unit size so the tolerance is relative
    double lo = 1e300, hi = -1e300;
    for (double x : b.pos) lo = std::fmin(lo, x), hi = std::fmax(hi, x);
    std::vector<double> P(3 * (size_t)h.nVerts[L]), C;
    for (size_t i = 0; i < b.pos.size(); i++) P[i] = b.pos[i] / (hi - lo);
    double err1 = 0;
    long n = 0;
    bool ok = true;
    for (int k = 0; k < L && ok; k++) {
      C.assign(P.begin(), P.begin() + 3 * (size_t)h.nVerts[k]);
      lift_refineZero(plan, k, P.data());
      long c = compareStep(&h.lev[k], mesh_hierFaces(&h, k), C.data(), P.data(), &err1);
      ok = c > 0;
      n += c;
    }
    CHECKF(&tc, ok, "%s: OpenMesh result could not be matched", b.name.c_str());
    CHECKF(&tc, err1 < 1e-12, "%s: |refineZero - OpenMesh CatmullClarkT| = %g", b.name.c_str(), err1);
    if (ok) compared++, values += n, worst = std::fmax(worst, err1);
    lift_planFree(plan);
    mesh_freeHier(&h);
  }
  std::printf("OpenMesh CatmullClarkT: %d meshes (%d from CGAL), %ld values compared, max deviation %.2e\n", compared,
              cgalRead, values, worst);
  CHECKF(&tc, compared >= 5 + (haveTar ? 5 : 0), "only %d meshes compared", compared);
  return t_report("tx_cc_openmesh", &tc);
}
