// tx_loop_openmesh.cpp -- oracle: lift_refineZero of the Loop scheme against OpenMesh's LoopT on CGAL's
// sample meshes (extracted from /usr/share/doc/libcgal-dev/data.tar.gz at test time, when present).
// Old vertices keep their OpenMesh handles; an edge point is matched by its two old neighbours.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/LoopT.hh>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>
#include <unistd.h>
extern "C" {
#include "lift.h"
#include "mesh_hier.h"
#include "test.h"
}

struct Traits : OpenMesh::DefaultTraits {
  typedef OpenMesh::Vec3d Point;
  typedef OpenMesh::Vec3d Normal; // LoopT sums neighbours as Normal (float by default)
};
typedef OpenMesh::TriMesh_ArrayKernelT<Traits> OMesh;

static int oneMesh(t_Counts *tc, const std::string &path, int L) {
  OMesh om;
  if (!OpenMesh::IO::read_mesh(om, path)) return 0;
  const uint32_t nv = (uint32_t)om.n_vertices(), nf = (uint32_t)om.n_faces();
  std::vector<uint32_t> start(1, 0), idx;
  for (auto f : om.faces()) {
    for (auto v : om.fv_range(f)) idx.push_back((uint32_t)v.idx());
    start.push_back((uint32_t)idx.size());
  }
  mesh_Hier h;
  mesh_Err err = {{0}};
  if (nv == 0 || mesh_buildHier(&h, LIFT_TOPO_TRI, L, nv, nf, start.data(), idx.data(), 1u << 22, &err) != 0) {
    printf("loop_openmesh: skipping %s (%s)\n", path.c_str(), err.msg);
    return 0;
  }
  std::vector<lift_Scheme> sch(L, LIFT_LOOP);
  lift_Plan *plan = nullptr;
  CHECK(tc, lift_planCreate(&plan, h.lev, L, sch.data()) == LIFT_OK);
  std::vector<double> pos(3 * (size_t)h.nVerts[L]);
  double extent = 0;
  for (auto v : om.vertices())
    for (int c = 0; c < 3; c++) {
      pos[3 * v.idx() + c] = om.point(v)[c];
      extent = std::fmax(extent, std::fabs(om.point(v)[c]));
    }
  std::vector<uint32_t> perm(nv); // my slot -> OpenMesh vertex index
  for (uint32_t i = 0; i < nv; i++) perm[i] = i;
  OpenMesh::Subdivider::Uniform::LoopT<OMesh, double> loop;
  double worst = 0;
  bool matched = true;
  for (int k = 0; k < L && matched; k++) {
    const lift_Level *lv = &h.lev[k];
    lift_refineZero(plan, k, pos.data());
    const size_t nOld = om.n_vertices();
    loop.attach(om);
    loop(1);
    loop.detach();
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> edgePoint;
    for (size_t i = nOld; i < om.n_vertices(); i++) {
      std::vector<uint32_t> old;
      for (auto w : om.vv_range(OMesh::VertexHandle((int)i)))
        if ((size_t)w.idx() < nOld) old.push_back((uint32_t)w.idx());
      if (old.size() == 2) edgePoint[{std::min(old[0], old[1]), std::max(old[0], old[1])}] = (uint32_t)i;
    }
    std::vector<uint32_t> next(lv->nFine);
    for (uint32_t i = 0; i < lv->nv; i++) next[i] = perm[i];
    for (uint32_t e = 0; e < lv->ne; e++) {
      uint32_t a = perm[lv->edgeVerts[2 * e]], b = perm[lv->edgeVerts[2 * e + 1]];
      auto it = edgePoint.find({std::min(a, b), std::max(a, b)});
      if (it == edgePoint.end()) { matched = false; break; }
      next[lv->nv + e] = it->second;
    }
    CHECKF(tc, matched && om.n_vertices() == lv->nFine, "%s level %d: vertex matching failed", path.c_str(), k + 1);
    if (!matched) break;
    perm = next;
    for (uint32_t i = 0; i < lv->nFine; i++) {
      auto p = om.point(OMesh::VertexHandle((int)perm[i]));
      for (int c = 0; c < 3; c++) worst = std::fmax(worst, std::fabs(pos[3 * (size_t)i + c] - p[c]));
    }
  }
  double rel = extent > 0 ? worst / extent : worst;
  CHECKF(tc, rel <= 1e-9, "%s: Loop zero-detail differs from OpenMesh LoopT by %g (relative)", path.c_str(), rel);
  printf("loop_openmesh: %-28s %6u -> %8u vertices, L=%d, max relative difference %.2e\n",
         path.substr(path.rfind('/') + 1).c_str(), nv, h.nVerts[L], L, rel);
  lift_planFree(plan);
  mesh_freeHier(&h);
  return 1;
}

int main() {
  t_Counts tc = {0, 0};
  const char *tarball = "/usr/share/doc/libcgal-dev/data.tar.gz";
  FILE *f = fopen(tarball, "rb");
  if (!f) {
    printf("loop_openmesh: %s not present (install libcgal-dev); only the built-in mesh is checked\n", tarball);
  } else {
    fclose(f);
  }
  const char *tmp = getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
  char dir[512];
  snprintf(dir, sizeof dir, "%s/sl_tx_loop.%d", tmp, (int)getpid());
  std::string d(dir);
  std::vector<std::string> names = {"tetrahedron.off", "octahedron.off", "icosahedron.off", "open_cube.off",
                                    "cube.off", "hole.off", "star.off"};
  int tested = 0;
  if (f) {
    std::string cmd = "mkdir -p " + d + " && tar xzf " + tarball + " -C " + d;
    for (auto &n : names) cmd += " data/meshes/" + n;
    cmd += " 2>/dev/null";
    if (system(cmd.c_str()) != 0) printf("loop_openmesh: some sample meshes are missing from the tarball\n");
    for (auto &n : names) tested += oneMesh(&tc, d + "/data/meshes/" + n, 3);
    std::string rm = "rm -rf " + d;
    if (system(rm.c_str()) != 0) printf("loop_openmesh: could not remove %s\n", dir);
    CHECKF(&tc, tested >= 3, "only %d CGAL meshes could be compared", tested);
  }
  {  // always: a generated bipyramid with valence-9 apexes, written as OFF
    std::string p = std::string(dir) + ".off";
    FILE *o = fopen(p.c_str(), "w");
    const int n = 9;
    fprintf(o, "OFF\n%d %d 0\n", n + 2, 2 * n);
    for (int i = 0; i < n; i++) fprintf(o, "%.17g %.17g %d\n", cos(2 * 3.14159265358979 * i / n), sin(2 * 3.14159265358979 * i / n), i % 2);
    fprintf(o, "0 0 1.5\n0 0 -1.5\n");
    for (int i = 0; i < n; i++) fprintf(o, "3 %d %d %d\n3 %d %d %d\n", i, (i + 1) % n, n, (i + 1) % n, i, n + 1);
    fclose(o);
    CHECK(&tc, oneMesh(&tc, p, 3) == 1);
    remove(p.c_str());
  }
  return t_report("loop_openmesh", &tc);
}
