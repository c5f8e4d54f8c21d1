// om_gen.cpp -- semi-regular benchmark meshes made by a peer library: reads an OFF base mesh (e.g. CGAL's
// data/meshes/*.off), refines it L times with OpenMesh's LoopT (triangles) or CatmullClarkT (quads),
// quantizes the result to BITS bits over the largest bounding-box side and writes a binary int32 PLY.
// Built by bench/run.sh:  c++ -O2 -Ibench corpus/om_gen.cpp -lOpenMeshTools -lOpenMeshCore
// Usage: om_gen loop|cc LEVELS BITS in.off out.ply
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/CatmullClarkT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/LoopT.hh>

#include "bench_util.h"

typedef OpenMesh::TriMesh_ArrayKernelT<> TriMesh;
typedef OpenMesh::PolyMesh_ArrayKernelT<> PolyMesh;

template <class M>
static int quantizeAndWrite(M &mesh, int bits, const char *out, const std::string &comment) {
  mesh.garbage_collection();
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (auto v : mesh.vertices()) {
    const auto p = mesh.point(v);
    for (int k = 0; k < 3; k++) { lo[k] = std::min(lo[k], (double)p[k]); hi[k] = std::max(hi[k], (double)p[k]); }
  }
  const double ext = std::max(hi[0] - lo[0], std::max(hi[1] - lo[1], hi[2] - lo[2]));
  if (!(ext > 0)) { fprintf(stderr, "om_gen: degenerate bounding box\n"); return 1; }
  const double step = ext / (std::ldexp(1.0, bits) - 1);
  bn_Mesh m;
  m.nv = (uint32_t)mesh.n_vertices();
  m.nf = (uint32_t)mesh.n_faces();
  std::vector<int32_t> pos(3 * (size_t)m.nv);
  std::vector<uint32_t> fs(1, 0), fi;
  for (auto v : mesh.vertices()) {
    const auto p = mesh.point(v);
    for (int k = 0; k < 3; k++) pos[3 * (size_t)v.idx() + (size_t)k] = (int32_t)std::lround(((double)p[k] - lo[k]) / step);
  }
  for (auto f : mesh.faces()) {
    for (auto v : mesh.fv_range(f)) fi.push_back((uint32_t)v.idx());
    fs.push_back((uint32_t)fi.size());
  }
  m.pos = pos.data();
  m.faceStart = fs.data();
  m.faceIdx = fi.data();
  char c[256];
  snprintf(c, sizeof c, "%s origin %.17g %.17g %.17g step %.17g", comment.c_str(), lo[0], lo[1], lo[2], step);
  if (bn_writePly(out, &m, c)) { fprintf(stderr, "om_gen: cannot write %s\n", out); return 1; }
  fprintf(stderr, "om_gen: %s: %u vertices, %u faces\n", out, m.nv, m.nf);
  return 0;
}

int main(int argc, char **argv) {
  if (argc != 6 || (strcmp(argv[1], "loop") && strcmp(argv[1], "cc"))) {
    fprintf(stderr, "usage: om_gen loop|cc LEVELS BITS in.off out.ply\n");
    return 2;
  }
  const int levels = atoi(argv[2]), bits = atoi(argv[3]);
  if (levels < 0 || levels > 8 || bits < 4 || bits > 30) { fprintf(stderr, "om_gen: LEVELS 0..8, BITS 4..30\n"); return 2; }
  const std::string comment = std::string("om_gen ") + argv[1] + " levels " + argv[2] + " base " + argv[4];
  if (!strcmp(argv[1], "loop")) {
    TriMesh mesh;
    if (!OpenMesh::IO::read_mesh(mesh, argv[4])) { fprintf(stderr, "om_gen: cannot read %s\n", argv[4]); return 1; }
    OpenMesh::Subdivider::Uniform::LoopT<TriMesh> sub;
    sub.attach(mesh);
    sub(levels);
    sub.detach();
    return quantizeAndWrite(mesh, bits, argv[5], comment);
  }
  PolyMesh mesh;
  if (!OpenMesh::IO::read_mesh(mesh, argv[4])) { fprintf(stderr, "om_gen: cannot read %s\n", argv[4]); return 1; }
  OpenMesh::Subdivider::Uniform::CatmullClarkT<PolyMesh> sub;
  sub.attach(mesh);
  sub(levels);
  sub.detach();
  return quantizeAndWrite(mesh, bits, argv[5], comment);
}
