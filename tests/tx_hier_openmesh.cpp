// tx_hier_openmesh.cpp -- oracle for the refinement topology of mesh_buildHier: OpenMesh's CatmullClarkT
// (PolyMesh) and LoopT (TriMesh) refine the same base meshes L = 1..4 times; at every level we compare
// vertex and face counts, valence histograms, and every face as an oriented cycle after mapping the
// vertices by position. Our positions come from rm_subdivide (true Catmull-Clark / Loop) on the hierarchy
// tables, so the mapping depends only on the refinement rules, never on OpenMesh's handle order.
// OpenMesh's boundary rules: LoopT uses (vl + 6v + vr)/8 and edge midpoints, as rm_subdivide does;
// CatmullClarkT moves an old boundary vertex to (v + m_l + m_r)/3 with m = boundary edge midpoints, i.e.
// (vl + 4v + vr)/6 instead of the cubic B-spline rule (vl + 6v + vr)/8. We apply OpenMesh's rule to our
// positions for the CC oracle only (it does not touch the topology being checked).
// Bases: the tests/t_gen.h generators (plus triangulations for Loop), lightly jittered so positions are
// generic, and CGAL OFF meshes extracted from /usr/share/doc/libcgal-dev/data.tar.gz when present.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/CatmullClarkT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/LoopT.hh>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>
#include <unistd.h>

extern "C" {
#include "lift.h"
#include "mesh_hier.h"
#include "remesh.h"
#include "test.h"
#include "t_gen.h"
}

struct DTraits : public OpenMesh::DefaultTraits {
  typedef OpenMesh::Vec3d Point;
  typedef OpenMesh::Vec3d Normal;  // LoopT accumulates in Normal: keep it double too
};
typedef OpenMesh::PolyMesh_ArrayKernelT<DTraits> PMesh;
typedef OpenMesh::TriMesh_ArrayKernelT<DTraits> TMesh;

static const uint64_t kMaxFineFaces = 100000;  // keeps the whole program within seconds (also under ASan)

struct Base {
  std::string name;
  std::vector<double> pos;  // normalized to unit extent
  std::vector<uint32_t> start, idx;
  uint32_t nv() const { return (uint32_t)(pos.size() / 3); }
  uint32_t nf() const { return (uint32_t)(start.size() - 1); }
};

static void normalize(Base &b, unsigned long long seed, double jitter) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (size_t i = 0; i < b.pos.size(); i++) lo[i % 3] = std::fmin(lo[i % 3], b.pos[i]), hi[i % 3] = std::fmax(hi[i % 3], b.pos[i]);
  double ext = std::fmax(hi[0] - lo[0], std::fmax(hi[1] - lo[1], hi[2] - lo[2]));
  if (!(ext > 0)) ext = 1;
  for (size_t i = 0; i < b.pos.size(); i++) {
    double r = (double)(t_rand(&seed) >> 11) / 9007199254740992.0 - 0.5;
    b.pos[i] = (b.pos[i] - lo[i % 3]) / ext + jitter * r;
  }
}

static bool fromGen(Base &b, const std::string &name, int rc, mesh_Mesh *m, bool triangulate) {
  mesh_Mesh t;
  memset(&t, 0, sizeof t);
  if (rc != 0) return false;
  if (triangulate) {
    if (tg_triangulate(&t, m)) { mesh_free(m); return false; }
    mesh_free(m);
    *m = t;
  }
  b.name = name + (triangulate ? "/tri" : "");
  b.pos.assign(3 * (size_t)m->nv, 0);
  for (size_t i = 0; i < 3 * (size_t)m->nv; i++) b.pos[i] = m->ipos[i];
  b.start.assign(m->faceStart, m->faceStart + m->nf + 1);
  b.idx.assign(m->faceIdx, m->faceIdx + m->faceStart[m->nf]);
  mesh_free(m);
  normalize(b, 1234567 + b.pos.size(), 1e-3);
  return true;
}

static std::vector<Base> genBases(bool tri) {
  std::vector<Base> out;
  mesh_Mesh m;
  auto add = [&](const std::string &name, int rc, bool mustTri) {
    Base b;
    if (fromGen(b, name, rc, &m, mustTri)) out.push_back(b);
  };
  memset(&m, 0, sizeof m);
  add("tetra", tg_tetra(&m), false);
  add("octa", tg_octa(&m), false);
  add("icosa", tg_icosa(&m), false);
  add("cube", tg_cube(&m), tri);
  for (uint32_t n = 3; n <= 8; n++) add("prism" + std::to_string(n), tg_prism(&m, n), tri);
  add("grid3x2 (boundary)", tg_grid(&m, 3, 2), tri);
  add("torus4x3 (genus 1)", tg_torus(&m, 4, 3), tri);
  add("voxel ring (genus 1)", tg_voxelRing(&m), tri);
  add("voxel genus 2", tg_genus2(&m), tri);
  return out;
}

// Our reader (OpenMesh's OFF reader chokes on the '#' comment lines of some CGAL files).
static bool readOff(Base &b, const std::string &path, const std::string &name) {
  mesh_Mesh m;
  mesh_Err err = {{0}};
  memset(&m, 0, sizeof m);
  if (mesh_read(&m, path.c_str(), MESH_FMT_OFF, &err) != MESH_OK) {
    printf("hier_openmesh: %s: %s\n", name.c_str(), err.msg);
    return false;
  }
  b.name = name;
  b.pos.assign(3 * (size_t)m.nv, 0);
  for (size_t i = 0; i < 3 * (size_t)m.nv; i++) b.pos[i] = m.ipos ? (double)m.ipos[i] : m.fpos[i];
  b.start.assign(m.faceStart, m.faceStart + m.nf + 1);
  b.idx.assign(m.faceIdx, m.faceIdx + m.faceStart[m.nf]);
  bool ok = m.nf > 0;
  mesh_free(&m);
  normalize(b, 99 + b.pos.size(), 1e-4);
  return ok;
}

template <class OM>
static bool toOpenMesh(OM &m, const Base &b) {
  std::vector<typename OM::VertexHandle> vh;
  for (uint32_t i = 0; i < b.nv(); i++)
    vh.push_back(m.add_vertex(typename OM::Point(b.pos[3 * i], b.pos[3 * i + 1], b.pos[3 * i + 2])));
  for (uint32_t f = 0; f < b.nf(); f++) {
    std::vector<typename OM::VertexHandle> c;
    for (uint32_t j = b.start[f]; j < b.start[f + 1]; j++) c.push_back(vh[b.idx[j]]);
    if (!m.add_face(c).is_valid()) return false;
  }
  return true;
}

// Spatial hash over our slot positions: nearest slot to a query point, within tol.
struct PosIndex {
  double cell;
  std::unordered_map<uint64_t, std::vector<uint32_t>> grid;
  const double *p;
  static uint64_t key(int64_t x, int64_t y, int64_t z) {
    uint64_t k = (uint64_t)x * 0x9e3779b97f4a7c15ULL ^ (uint64_t)y * 0xc2b2ae3d27d4eb4fULL ^ (uint64_t)z * 0x165667b19e3779f9ULL;
    return k ^ (k >> 29);
  }
  PosIndex(const double *pos, uint32_t n, double c) : cell(c), p(pos) {
    for (uint32_t i = 0; i < n; i++)
      grid[key(std::llround(pos[3 * i] / cell), std::llround(pos[3 * i + 1] / cell), std::llround(pos[3 * i + 2] / cell))].push_back(i);
  }
  uint32_t nearest(const double q[3], double tol) const {
    int64_t c[3];
    for (int k = 0; k < 3; k++) c[k] = std::llround(q[k] / cell);
    uint32_t best = LIFT_NONE;
    double bd = tol * tol;
    for (int dx = -1; dx <= 1; dx++)
      for (int dy = -1; dy <= 1; dy++)
        for (int dz = -1; dz <= 1; dz++) {
          auto it = grid.find(key(c[0] + dx, c[1] + dy, c[2] + dz));
          if (it == grid.end()) continue;
          for (uint32_t i : it->second) {
            double d = 0;
            for (int k = 0; k < 3; k++) d += (p[3 * i + k] - q[k]) * (p[3 * i + k] - q[k]);
            if (d <= bd) bd = d, best = i;
          }
        }
    return best;
  }
};

static std::vector<uint32_t> canonical(std::vector<uint32_t> c) {  // oriented cycle, smallest slot first
  std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
  return c;
}

static std::map<uint32_t, uint32_t> ourValences(const lift_Csr *faces, uint32_t nv) {
  std::vector<uint32_t> val(nv, 0);
  std::unordered_set<uint64_t> seen;
  for (uint32_t f = 0; f < faces->rows; f++) {
    uint32_t a = faces->start[f], n = faces->start[f + 1] - a;
    for (uint32_t j = 0; j < n; j++) {
      uint32_t u = faces->idx[a + j], v = faces->idx[a + (j + 1) % n];
      if (seen.insert((uint64_t)std::min(u, v) << 32 | std::max(u, v)).second) val[u]++, val[v]++;
    }
  }
  std::map<uint32_t, uint32_t> hist;
  for (uint32_t x : val) hist[x]++;
  return hist;
}

struct Tally {
  int meshes = 0, levels = 0;
  uint64_t faces = 0;
};

// Refine b L times on both sides and compare every level. Returns false if a level did not match.
template <class OM, class Sub>
static bool runOne(t_Counts *tc, const Base &b, lift_Topology topo, Tally &tal) {
  const char *nm = b.name.c_str();
  uint64_t corners = b.idx.size();
  int L = 4;
  auto fineFaces = [&](int l) { return topo == LIFT_TOPO_QUAD ? corners << (2 * (l - 1)) : (uint64_t)b.nf() << (2 * l); };
  while (L > 1 && fineFaces(L) > kMaxFineFaces) L--;
  mesh_Hier h;
  mesh_Err err = {{0}};
  int rc = mesh_buildHier(&h, topo, L, b.nv(), b.nf(), b.start.data(), b.idx.data(), 1u << 24, &err);
  CHECKF(tc, rc == MESH_OK, "%s: mesh_buildHier failed: %s", nm, err.msg);
  if (rc != MESH_OK) return false;
  OM om;
  bool built = toOpenMesh(om, b);
  CHECKF(tc, built, "%s: OpenMesh rejected the base mesh", nm);
  Sub sub;
  bool ok = built;
  std::vector<double> P(b.pos), Q;
  if (ok) sub.attach(om);
  for (int k = 0; k < L && ok; k++) {
    const lift_Level *lv = &h.lev[k];
    Q.assign(3 * (size_t)lv->nFine, 0);
    rm_subdivide(lv, P.data(), Q.data());
    if (topo == LIFT_TOPO_QUAD)  // OpenMesh's CatmullClarkT boundary vertex rule, see the file comment
      for (uint32_t v = 0; v < lv->nv; v++)
        if (lv->vertBoundary[v]) {
          uint32_t a = lv->vertVerts.start[v], l = lv->vertVerts.idx[a], r = lv->vertVerts.idx[lv->vertVerts.start[v + 1] - 1];
          for (int c = 0; c < 3; c++) Q[3 * v + c] = (4 * P[3 * v + c] + P[3 * l + c] + P[3 * r + c]) / 6;
        }
    P.swap(Q);
    sub(1);
    const int lvl = k + 1;
    const uint32_t nv = h.nVerts[lvl], nf = h.nFaces[lvl];
    const lift_Csr *faces = mesh_hierFaces(&h, lvl);
    bool counts = om.n_vertices() == nv && om.n_faces() == nf && faces->rows == nf;
    CHECKF(tc, counts, "%s level %d: OpenMesh %zu vertices %zu faces, ours %u vertices %u faces", nm, lvl,
           (size_t)om.n_vertices(), (size_t)om.n_faces(), nv, nf);
    if (!counts) { ok = false; break; }
    std::map<uint32_t, uint32_t> omHist;
    for (auto v : om.vertices()) omHist[(uint32_t)om.valence(v)]++;
    CHECKF(tc, omHist == ourValences(faces, nv), "%s level %d: valence histograms differ", nm, lvl);
    // vertex map by position: OpenMesh vertex -> our slot, must be a bijection
    PosIndex index(P.data(), nv, 1e-6);
    std::vector<uint32_t> map(nv, LIFT_NONE), used(nv, 0);
    uint32_t unmatched = 0, reused = 0;
    for (auto v : om.vertices()) {
      const auto &p = om.point(v);
      double q[3] = {p[0], p[1], p[2]};
      uint32_t s = index.nearest(q, 1e-9);
      if (s == LIFT_NONE) { unmatched++; continue; }
      if (used[s]++) reused++;
      map[v.idx()] = s;
    }
    CHECKF(tc, unmatched == 0 && reused == 0, "%s level %d: position map: %u OpenMesh vertices unmatched, %u slots hit twice",
           nm, lvl, unmatched, reused);
    if (unmatched || reused) { ok = false; break; }
    std::vector<std::vector<uint32_t>> theirs, ours;
    for (auto f : om.faces()) {
      std::vector<uint32_t> c;
      for (auto v : om.fv_range(f)) c.push_back(map[v.idx()]);
      theirs.push_back(canonical(c));
    }
    for (uint32_t f = 0; f < nf; f++)
      ours.push_back(canonical(std::vector<uint32_t>(faces->idx + faces->start[f], faces->idx + faces->start[f + 1])));
    std::sort(theirs.begin(), theirs.end());
    std::sort(ours.begin(), ours.end());
    size_t diff = 0;
    for (size_t i = 0; i < nf; i++) diff += theirs[i] != ours[i];
    CHECKF(tc, diff == 0, "%s level %d: %zu of %u sorted oriented faces differ", nm, lvl, diff, nf);
    if (diff) ok = false;
    tal.levels++, tal.faces += nf;
  }
  if (built) sub.detach();
  if (ok) tal.meshes++;
  printf("hier_openmesh: %-4s %-28s %5u v %5u f -> L=%d %7u v %7u f %s\n", topo == LIFT_TOPO_QUAD ? "cc" : "loop", nm,
         b.nv(), b.nf(), L, h.nVerts[L], h.nFaces[L], ok ? "same" : "DIFFERENT");
  mesh_freeHier(&h);
  return ok;
}

int main() {
  t_Counts tc = {0, 0};
  std::vector<Base> quad = genBases(false), tri = genBases(true);
  const char *tarball = "/usr/share/doc/libcgal-dev/data.tar.gz";
  // CGAL sample meshes: closed polygon meshes of genus 0..3, quad meshes with boundary, triangle meshes
  const char *ccNames[] = {"cube_quad", "cube_poly", "cross_quad", "corner_poly", "torus_quad", "3torus", "P", "mpi",
                           "double-torus-example", "eight", "corner_with_hole", "quads_to_stitch", "hedra_open"};
  const char *loopNames[] = {"tetrahedron", "octahedron", "icosahedron", "cube", "cross", "star", "tripod", "eight",
                             "pipe", "blob-closed", "blob", "corner_tris_with_hole", "patch-23", "hedra_open", "open_cube"};
  int cgal = 0, cgalWanted = 0;
  bool haveTar = access(tarball, R_OK) == 0;
  if (haveTar) {
    const char *tmp = getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
    std::string dir = std::string(tmp) + "/sl_tx_hier." + std::to_string((long)getpid());
    std::string cmd = "mkdir -p " + dir + " && tar xzf " + tarball + " -C " + dir;
    std::set<std::string> members;  // tar fails on a member named twice
    for (const char *n : ccNames) members.insert(n);
    for (const char *n : loopNames) members.insert(n);
    for (const std::string &n : members) cmd += " data/meshes/" + n + ".off";
    CHECKF(&tc, std::system((cmd + " 2>/dev/null").c_str()) == 0, "extracting CGAL meshes from %s failed", tarball);
    for (int pass = 0; pass < 2; pass++) {
      const char *const *names = pass ? loopNames : ccNames;
      size_t n = pass ? sizeof loopNames / sizeof *loopNames : sizeof ccNames / sizeof *ccNames;
      for (size_t i = 0; i < n; i++) {
        Base b;
        bool read = readOff(b, dir + "/data/meshes/" + names[i] + ".off", std::string("cgal ") + names[i]);
        CHECKF(&tc, read, "cannot read CGAL mesh %s", names[i]);
        cgalWanted++;
        if (read) (pass ? tri : quad).push_back(b), cgal++;
      }
    }
    std::system(("rm -rf " + dir).c_str());
  } else {
    printf("hier_openmesh: note: %s not found (apt-get install libcgal-demo), CGAL meshes skipped\n", tarball);
  }
  Tally tq, tt;
  int sameQ = 0, sameT = 0;
  for (const Base &b : quad)
    sameQ += runOne<PMesh, OpenMesh::Subdivider::Uniform::CatmullClarkT<PMesh>>(&tc, b, LIFT_TOPO_QUAD, tq);
  for (const Base &b : tri)
    sameT += runOne<TMesh, OpenMesh::Subdivider::Uniform::LoopT<TMesh, double>>(&tc, b, LIFT_TOPO_TRI, tt);
  CHECKF(&tc, sameQ == (int)quad.size() && sameT == (int)tri.size(), "CC %d/%zu, Loop %d/%zu meshes agree", sameQ,
         quad.size(), sameT, tri.size());
  CHECKF(&tc, cgal == cgalWanted, "only %d of %d CGAL meshes read", cgal, cgalWanted);
  printf("hier_openmesh: CatmullClarkT %d meshes, %d levels, %llu faces; LoopT %d meshes, %d levels, %llu faces "
         "(%d CGAL bases) agree with mesh_buildHier\n",
         tq.meshes, tq.levels, (unsigned long long)tq.faces, tt.meshes, tt.levels, (unsigned long long)tt.faces, cgal);
  return t_report("hier_openmesh", &tc);
}
