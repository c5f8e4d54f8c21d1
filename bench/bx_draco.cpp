// bx_draco.cpp -- the Draco baseline (issue 6): each integer mesh is built with an int32 POSITION
// attribute (lossless, no quantization), encoded with Edgebreaker at compression levels 0..10
// (speed = 10 - level, as draco_encoder -cl does), and, for meshes with polygons, also with polygons
// preserved (the "added_edges" corner attribute that draco_encoder -preserve_polygons adds). Every
// encoding is decoded and compared with the input as sets (Draco reorders vertices and faces) before
// any figure is printed; a mismatch prints verified=0 and makes the exit status non-zero.
//
// Output: CSV rows on stdout (header first):
//   codec,mesh,V,F,scheme,level,bytes,enc_ms,dec_ms,enc_kib,dec_kib,verified
// V and F are the input mesh's vertex and polygon counts; times are best of N after a warm-up;
// *_kib is the growth of peak RSS during one call, measured in a forked child.
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "draco/compression/decode.h"
#include "draco/compression/encode.h"
#include "draco/mesh/mesh.h"
#include "draco/metadata/geometry_metadata.h"

#include "bench_util.h"
#include "sublift.h"

namespace {

// A polygon soup in canonical form: each polygon is a fixed-width record (degree, then the positions
// of its corners starting at the lexicographically smallest rotation, zero padded). Sorting the
// records makes comparison order-independent while keeping orientation.
struct Soup {
  int width = 0;  // ints per record
  std::vector<int32_t> rec;
  size_t count() const { return width ? rec.size() / (size_t)width : 0; }
};

int maxDegree(const bn_Mesh &m) {
  uint32_t d = 3;
  for (uint32_t f = 0; f < m.nf; f++) d = std::max(d, m.faceStart[f + 1] - m.faceStart[f]);
  return (int)d;
}

// Appends polygon (corner positions pts[0..deg-1], 3 ints each) in canonical rotation.
void addPolygon(Soup *s, const int32_t *const *pts, int deg) {
  int best = 0;
  for (int r = 1; r < deg; r++) {
    for (int k = 0; k < deg; k++) {
      const int32_t *a = pts[(r + k) % deg], *b = pts[(best + k) % deg];
      int c = 0;
      for (int j = 0; j < 3 && !c; j++) c = (a[j] > b[j]) - (a[j] < b[j]);
      if (c < 0) { best = r; break; }
      if (c > 0) break;
    }
  }
  size_t at = s->rec.size();
  s->rec.resize(at + (size_t)s->width, 0);
  s->rec[at] = deg;
  for (int k = 0; k < deg; k++)
    for (int j = 0; j < 3; j++) s->rec[at + 1 + 3 * (size_t)k + (size_t)j] = pts[(best + k) % deg][j];
}

void sortSoup(Soup *s) {
  const size_t n = s->count(), w = (size_t)s->width;
  std::vector<uint32_t> ord(n);
  for (size_t i = 0; i < n; i++) ord[i] = (uint32_t)i;
  const int32_t *r = s->rec.data();
  std::sort(ord.begin(), ord.end(), [r, w](uint32_t a, uint32_t b) {
    return std::lexicographical_compare(r + a * w, r + a * w + w, r + b * w, r + b * w + w);
  });
  std::vector<int32_t> out(s->rec.size());
  for (size_t i = 0; i < n; i++) std::copy(r + ord[i] * w, r + ord[i] * w + w, out.begin() + (ptrdiff_t)(i * w));
  s->rec.swap(out);
}

// Canonical form of the input: triangulated (fan from corner 0, as Draco's PLY reader does) or as
// polygons.
Soup inputSoup(const bn_Mesh &m, bool polygons, int width) {
  Soup s;
  s.width = width;
  const int32_t *pts[BN_MAX_DEGREE];
  for (uint32_t f = 0; f < m.nf; f++) {
    const uint32_t *c = m.faceIdx + m.faceStart[f];
    const int deg = (int)(m.faceStart[f + 1] - m.faceStart[f]);
    if (polygons) {
      for (int k = 0; k < deg; k++) pts[k] = m.pos + 3 * (size_t)c[k];
      addPolygon(&s, pts, deg);
    } else {
      for (int t = 0; t + 2 < deg; t++) {
        pts[0] = m.pos + 3 * (size_t)c[0];
        pts[1] = m.pos + 3 * (size_t)c[t + 1];
        pts[2] = m.pos + 3 * (size_t)c[t + 2];
        addPolygon(&s, pts, 3);
      }
    }
  }
  sortSoup(&s);
  return s;
}

std::vector<int32_t> sortedPositions(const int32_t *p, size_t n) {
  std::vector<std::array<int32_t, 3>> v(n);
  for (size_t i = 0; i < n; i++) v[i] = {p[3 * i], p[3 * i + 1], p[3 * i + 2]};
  std::sort(v.begin(), v.end());
  std::vector<int32_t> out(3 * n);
  for (size_t i = 0; i < n; i++) std::copy(v[i].begin(), v[i].end(), out.begin() + (ptrdiff_t)(3 * i));
  return out;
}

struct Reference {
  std::vector<int32_t> positions;  // sorted
  Soup tris, polys;
  bool hasPolygons = false;
  bool distinct = true;  // no two input vertices share a position
};

std::unique_ptr<draco::Mesh> buildMesh(const bn_Mesh &m, bool polygons) {
  std::unique_ptr<draco::Mesh> dm(new draco::Mesh());
  size_t ntri = 0;
  for (uint32_t f = 0; f < m.nf; f++) ntri += m.faceStart[f + 1] - m.faceStart[f] - 2;
  draco::GeometryAttribute ga;
  ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_INT32, false, 3 * sizeof(int32_t), 0);
  if (!polygons) {
    dm->set_num_points(m.nv);
    const int id = dm->AddAttribute(ga, true, m.nv);
    draco::PointAttribute *pa = dm->attribute(id);
    for (uint32_t i = 0; i < m.nv; i++) pa->SetAttributeValue(draco::AttributeValueIndex(i), m.pos + 3 * (size_t)i);
    dm->SetNumFaces(ntri);
    draco::FaceIndex fi(0);
    for (uint32_t f = 0; f < m.nf; f++) {
      const uint32_t *c = m.faceIdx + m.faceStart[f];
      for (uint32_t t = 0; t + 2 < m.faceStart[f + 1] - m.faceStart[f]; t++) {
        draco::Mesh::Face face = {draco::PointIndex(c[0]), draco::PointIndex(c[t + 1]), draco::PointIndex(c[t + 2])};
        dm->SetFace(fi++, face);
      }
    }
    return dm;
  }
  // One point per triangle corner, then merged: a point is a (position, added-edge flag) pair.
  dm->set_num_points((uint32_t)(3 * ntri));
  const int pid = dm->AddAttribute(ga, false, m.nv);
  draco::PointAttribute *pa = dm->attribute(pid);
  for (uint32_t i = 0; i < m.nv; i++) pa->SetAttributeValue(draco::AttributeValueIndex(i), m.pos + 3 * (size_t)i);
  draco::GeometryAttribute gf;
  gf.Init(draco::GeometryAttribute::GENERIC, nullptr, 1, draco::DT_UINT8, false, 1, 0);
  const int fid = dm->AddAttribute(gf, false, 2);
  draco::PointAttribute *fa = dm->attribute(fid);
  for (uint8_t v = 0; v < 2; v++) fa->SetAttributeValue(draco::AttributeValueIndex(v), &v);
  std::unique_ptr<draco::AttributeMetadata> md(new draco::AttributeMetadata());
  md->AddEntryString("name", "added_edges");
  dm->AddAttributeMetadata(fid, std::move(md));
  dm->SetNumFaces(ntri);
  uint32_t p = 0;
  draco::FaceIndex fi(0);
  for (uint32_t f = 0; f < m.nf; f++) {
    const uint32_t *c = m.faceIdx + m.faceStart[f];
    const uint32_t nt = m.faceStart[f + 1] - m.faceStart[f] - 2;
    for (uint32_t t = 0; t < nt; t++) {
      const uint32_t v[3] = {c[0], c[t + 1], c[t + 2]};
      draco::Mesh::Face face;
      for (int k = 0; k < 3; k++, p++) {
        pa->SetPointMapEntry(draco::PointIndex(p), draco::AttributeValueIndex(v[k]));
        // Corner 1 of every fan triangle but the last faces the added diagonal (c[0], c[t+2]).
        fa->SetPointMapEntry(draco::PointIndex(p), draco::AttributeValueIndex(k == 1 && t + 1 < nt ? 1 : 0));
        face[k] = draco::PointIndex(p);
      }
      dm->SetFace(fi++, face);
    }
  }
  dm->DeduplicatePointIds();
  return dm;
}

// Compares a decoded Draco mesh with the reference; returns "" if equal, else the reason.
std::string verify(const draco::Mesh &dm, const Reference &ref, bool polygons) {
  const draco::PointAttribute *pa = dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (!pa) return "no position attribute";
  if (pa->data_type() != draco::DT_INT32 || pa->num_components() != 3) return "position attribute is not int32 x3";
  const size_t nval = pa->size();
  std::vector<int32_t> vals(3 * nval);
  for (size_t i = 0; i < nval; i++) pa->GetValue(draco::AttributeValueIndex((uint32_t)i), &vals[3 * i]);
  // Vertex identity: Draco may store one position value per vertex, or (at some speeds, with a second
  // attribute) one per point. When the input positions are distinct, values are merged by coordinates.
  std::vector<uint32_t> vid(nval);
  std::vector<int32_t> vpos;  // positions by vertex id
  if (ref.distinct) {
    std::vector<int32_t> u = sortedPositions(vals.data(), nval);
    size_t nu = 0;
    for (size_t i = 0; i < nval; i++)
      if (nu == 0 || !std::equal(&u[3 * i], &u[3 * i] + 3, &u[3 * (nu - 1)])) {
        std::copy(&u[3 * i], &u[3 * i] + 3, &u[3 * nu]);
        nu++;
      }
    u.resize(3 * nu);
    if (u != ref.positions) return "vertex positions differ (" + std::to_string(nu) + " distinct decoded, " +
                                   std::to_string(ref.positions.size() / 3) + " in the input)";
    for (size_t i = 0; i < nval; i++) {
      const int32_t *p = &vals[3 * i];
      const int32_t *lo = &u[0];
      size_t a = 0, b = nu;  // binary search in the sorted unique list
      while (a < b) {
        const size_t mid = (a + b) / 2;
        if (std::lexicographical_compare(lo + 3 * mid, lo + 3 * mid + 3, p, p + 3)) a = mid + 1;
        else b = mid;
      }
      vid[i] = (uint32_t)a;
    }
    vpos.swap(u);
  } else {
    if (nval * 3 != ref.positions.size())
      return "vertex count " + std::to_string(nval) + " != " + std::to_string(ref.positions.size() / 3);
    if (sortedPositions(vals.data(), nval) != ref.positions) return "vertex positions differ";
    for (size_t i = 0; i < nval; i++) vid[i] = (uint32_t)i;
    vpos = vals;
  }

  const draco::PointAttribute *fa = nullptr;
  if (polygons) {
    const int id = dm.GetAttributeIdByMetadataEntry("name", "added_edges");
    if (id < 0) return "added_edges attribute missing";
    fa = dm.attribute(id);
  }
  const uint32_t nt = dm.num_faces();
  std::vector<uint32_t> tv(3 * (size_t)nt);  // position value index per corner
  for (draco::FaceIndex f(0); f < nt; ++f)
    for (int k = 0; k < 3; k++) tv[3 * f.value() + (uint32_t)k] = vid[pa->mapped_index(dm.face(f)[k]).value()];
  // Union triangles across added edges (only one of the two triangles carries the flag).
  std::vector<uint32_t> parent(nt);
  for (uint32_t t = 0; t < nt; t++) parent[t] = t;
  auto find = [&parent](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  auto ekey = [](uint32_t a, uint32_t b) { return a < b ? (uint64_t)a << 32 | b : (uint64_t)b << 32 | a; };
  std::unordered_map<uint64_t, uint32_t> added;
  if (fa) {
    for (draco::FaceIndex f(0); f < nt; ++f)
      for (int k = 0; k < 3; k++) {
        uint8_t flag = 0;
        fa->GetMappedValue(dm.face(f)[k], &flag);
        if (flag) added[ekey(tv[3 * f.value() + (uint32_t)(k + 1) % 3], tv[3 * f.value() + (uint32_t)(k + 2) % 3])] = f.value();
      }
    for (uint32_t t = 0; t < nt; t++)
      for (int k = 0; k < 3; k++) {
        auto it = added.find(ekey(tv[3 * t + (uint32_t)k], tv[3 * t + (uint32_t)(k + 1) % 3]));
        if (it != added.end() && it->second != t) parent[find(t)] = find(it->second);
      }
  }
  std::vector<uint32_t> ord(nt);
  for (uint32_t t = 0; t < nt; t++) ord[t] = t;
  std::vector<uint32_t> root(nt);
  for (uint32_t t = 0; t < nt; t++) root[t] = find(t);
  std::stable_sort(ord.begin(), ord.end(), [&root](uint32_t a, uint32_t b) { return root[a] < root[b]; });
  const Soup &want = polygons ? ref.polys : ref.tris;
  Soup got;
  got.width = want.width;
  std::vector<std::pair<uint32_t, uint32_t>> bnd;
  const int32_t *pts[BN_MAX_DEGREE];
  for (size_t i = 0; i < nt;) {
    size_t j = i;
    while (j < nt && root[ord[j]] == root[ord[i]]) j++;
    bnd.clear();
    for (size_t g = i; g < j; g++) {
      const uint32_t t = ord[g];
      for (int k = 0; k < 3; k++) {
        const uint32_t a = tv[3 * t + (uint32_t)k], b = tv[3 * t + (uint32_t)(k + 1) % 3];
        if (j - i > 1 && added.count(ekey(a, b))) continue;  // interior diagonal of this polygon
        bnd.push_back({a, b});
      }
    }
    if (bnd.size() > BN_MAX_DEGREE) return "reconstructed polygon too large";
    // Chain the boundary edges into one cycle.
    int deg = 0;
    uint32_t cur = bnd[0].first;
    for (size_t s = 0; s < bnd.size(); s++) {
      size_t e = 0;
      while (e < bnd.size() && bnd[e].first != cur) e++;
      if (e == bnd.size()) return "polygon boundary is not a cycle";
      pts[deg++] = vpos.data() + 3 * (size_t)cur;
      cur = bnd[e].second;
    }
    if (cur != bnd[0].first) return "polygon boundary is not closed";
    if (deg * 3 + 1 > got.width) return "polygon degree " + std::to_string(deg) + " not in the input";
    addPolygon(&got, pts, deg);
    i = j;
  }
  if (got.count() != want.count()) return "face count " + std::to_string(got.count()) + " != " + std::to_string(want.count());
  sortSoup(&got);
  if (got.rec != want.rec) return "faces differ";
  return "";
}

struct Job {
  const draco::Mesh *mesh;
  int level;
  draco::EncoderBuffer out;
  const char *data;
  size_t size;
  std::unique_ptr<draco::Mesh> decoded;
};

int encodeOnce(void *ctx) {
  Job *j = static_cast<Job *>(ctx);
  draco::Encoder enc;
  enc.SetSpeedOptions(10 - j->level, 10 - j->level);
  enc.SetEncodingMethod(draco::MESH_EDGEBREAKER_ENCODING);
  j->out.Clear();
  return enc.EncodeMeshToBuffer(*j->mesh, &j->out).ok() ? 0 : 1;
}

int decodeOnce(void *ctx) {
  Job *j = static_cast<Job *>(ctx);
  draco::DecoderBuffer db;
  db.Init(j->data, j->size);
  draco::Decoder dec;
  auto r = dec.DecodeMeshFromBuffer(&db);
  if (!r.ok()) return 1;
  j->decoded = std::move(r).value();
  return j->decoded ? 0 : 1;
}

Reference makeReference(const bn_Mesh &m) {
  Reference ref;
  ref.positions = sortedPositions(m.pos, m.nv);
  ref.hasPolygons = maxDegree(m) > 3;
  for (size_t i = 3; i < ref.positions.size() && ref.distinct; i += 3)
    ref.distinct = !std::equal(&ref.positions[i], &ref.positions[i] + 3, &ref.positions[i - 3]);
  ref.tris = inputSoup(m, false, 10);
  if (ref.hasPolygons) ref.polys = inputSoup(m, true, 3 * maxDegree(m) + 1);
  return ref;
}

struct Opts {
  int runs = 10;
  double budget = 1.0;
  bool levels[11] = {true, true, true, true, true, true, true, true, true, true, true};
  bool timed[11] = {true, true, true, true, true, true, true, true, true, true, true};
  bool poly = true, mem = true;
};

int benchMesh(const char *name, const bn_Mesh &m, const Opts &o) {
  const Reference ref = makeReference(m);
  int bad = 0;
  for (int mode = 0; mode < (ref.hasPolygons && o.poly ? 2 : 1); mode++) {
    const bool polygons = mode == 1;
    const char *scheme = polygons ? "edgebreaker-poly" : "edgebreaker";
    std::unique_ptr<draco::Mesh> dm = buildMesh(m, polygons);
    // Pass 1: size and verify every requested level.
    size_t bytes[11] = {0};
    int ok[11] = {0}, smallest = -1;
    for (int cl = 0; cl <= 10; cl++) {
      if (!o.levels[cl]) continue;
      Job j;
      j.mesh = dm.get();
      j.level = cl;
      if (encodeOnce(&j)) { fprintf(stderr, "bx_draco: %s: Draco encode failed at -cl %d\n", name, cl); bad++; continue; }
      j.data = j.out.data();
      j.size = bytes[cl] = j.out.size();
      const std::string why = decodeOnce(&j) ? "Draco decode failed" : verify(*j.decoded, ref, polygons);
      if (!why.empty()) {
        fprintf(stderr, "bx_draco: %s: %s -cl %d: not lossless: %s\n", name, scheme, cl, why.c_str());
        bad++;
        continue;
      }
      ok[cl] = 1;
      if (smallest < 0 || bytes[cl] < bytes[smallest]) smallest = cl;
    }
    // Pass 2: time and measure the requested levels and the smallest encoding.
    for (int cl = 0; cl <= 10; cl++) {
      if (!o.levels[cl] || !bytes[cl]) continue;
      if (!ok[cl] || (!o.timed[cl] && cl != smallest)) {
        printf("draco,%s,%u,%u,%s,%d,%zu,,,,,%d\n", name, m.nv, m.nf, scheme, cl, bytes[cl], ok[cl]);
        continue;
      }
      Job j, je;  // j: the stream to decode; je: scratch for encoder timing
      j.mesh = je.mesh = dm.get();
      j.level = je.level = cl;
      if (encodeOnce(&j)) { bad++; continue; }
      j.data = j.out.data();
      j.size = j.out.size();
      const double encMs = bn_bestMs(encodeOnce, &je, o.runs, o.budget);
      const double decMs = bn_bestMs(decodeOnce, &j, o.runs, o.budget);
      j.decoded.reset();
      je.out.Clear();
      const long encK = o.mem ? bn_peakKiB(encodeOnce, &je) : -1;
      const long decK = o.mem ? bn_peakKiB(decodeOnce, &j) : -1;
      printf("draco,%s,%u,%u,%s,%d,%zu,%.3f,%.3f,%ld,%ld,1\n", name, m.nv, m.nf, scheme, cl, j.size, encMs, decMs,
             encK, decK);
      fflush(stdout);
    }
  }
  return bad;
}

// The whole file; false (with a message) if it cannot be opened.
bool readFile(const char *path, std::vector<char> *out) {
  FILE *f = fopen(path, "rb");
  if (!f) { fprintf(stderr, "bx_draco: cannot open %s\n", path); return false; }
  char tmp[65536];
  size_t n;
  while ((n = fread(tmp, 1, sizeof tmp, f)) > 0) out->insert(out->end(), tmp, tmp + n);
  fclose(f);
  return true;
}

// ---- paired timing: Draco best and a sublift stream of the same mesh, decoded alternately ------------------
struct SlJob {
  const void *src;
  size_t size;
  int threads; // sl_dParams.threads: 0 the library's default, 1 one thread
};

int slDecodeOnce(void *ctx) {
  const SlJob *j = static_cast<const SlJob *>(ctx);
  sl_Mesh out;
  sl_dParams dp;
  sl_defaultDParams(&dp);
  dp.threads = j->threads;
  const int rc = sl_decompress(&out, j->src, j->size, &dp);
  sl_freeMesh(&out);
  return rc < 0;
}

// "" if the stream decodes to the input (positions as a multiset, faces as position cycles), else the reason.
std::string verifySublift(const SlJob &j, const bn_Mesh &m, const Reference &ref) {
  sl_Mesh out;
  if (sl_decompress(&out, j.src, j.size, nullptr) < 0) return "sublift decode failed";
  const bn_Mesh view = {out.vertexCount, out.faceCount, out.pos, out.faceStart, out.faceIndex};
  std::string why;
  if (out.vertexCount != m.nv || out.faceCount != m.nf) why = "vertex or face count differs";
  else if (maxDegree(view) != maxDegree(m)) why = "face degrees differ";
  else if (sortedPositions(out.pos, out.vertexCount) != ref.positions) why = "vertex positions differ";
  else if (ref.hasPolygons ? inputSoup(view, true, ref.polys.width).rec != ref.polys.rec
                           : inputSoup(view, false, ref.tris.width).rec != ref.tris.rec)
    why = "faces differ";
  sl_freeMesh(&out);
  return why;
}

// The smallest verified Draco encoding over the requested levels and both modes ("Draco best", as report.py
// picks it), then its decoder and sl_decompress of `slift` timed alternately (bn_pairedBestMs), twice: with the
// library's default threads (paired-draco, paired-sublift rows) and with one thread (paired-draco-1t,
// paired-sublift-1t).
int benchPaired(const char *name, const bn_Mesh &m, const Opts &o, const char *slift) {
  std::vector<char> sl;
  if (!readFile(slift, &sl)) return 1;
  const Reference ref = makeReference(m);
  SlJob sj = {sl.data(), sl.size(), 0}, sj1 = {sl.data(), sl.size(), 1};
  const std::string slWhy = verifySublift(sj, m, ref);
  if (!slWhy.empty()) fprintf(stderr, "bx_draco: %s: %s does not reproduce the mesh: %s\n", name, slift, slWhy.c_str());
  std::unique_ptr<draco::Mesh> dm[2];
  Job best;
  int bestMode = -1, bestLevel = -1;
  for (int mode = 0; mode < (ref.hasPolygons && o.poly ? 2 : 1); mode++) {
    dm[mode] = buildMesh(m, mode == 1);
    for (int cl = 0; cl <= 10; cl++) {
      if (!o.levels[cl]) continue;
      Job j;
      j.mesh = dm[mode].get();
      j.level = cl;
      if (encodeOnce(&j)) continue;
      if (bestMode >= 0 && j.out.size() >= best.out.size()) continue;
      j.data = j.out.data();
      j.size = j.out.size();
      if (decodeOnce(&j) || !verify(*j.decoded, ref, mode == 1).empty()) continue;
      best.out.Clear();
      best.out.Encode(j.out.data(), j.out.size());
      bestMode = mode, bestLevel = cl;
    }
  }
  if (bestMode < 0) { fprintf(stderr, "bx_draco: %s: no lossless Draco encoding to pair with\n", name); return 1; }
  best.data = best.out.data();
  best.size = best.out.size();
  const char *scheme = bestMode ? "edgebreaker-poly" : "edgebreaker";
  int bad = !slWhy.empty();
  for (int t = 0; t < 2; t++) {
    double dMs = -1, sMs = -1;
    if (slWhy.empty() && bn_pairedBestMs(decodeOnce, &best, slDecodeOnce, t ? &sj1 : &sj, o.runs, o.budget, &dMs, &sMs))
      dMs = sMs = -1;
    const char *suffix = t ? "-1t" : "";
    printf("paired-draco%s,%s,%u,%u,%s,%d,%zu,,%.3f,,,1\n", suffix, name, m.nv, m.nf, scheme, bestLevel, best.size, dMs);
    // verified says whether the stream reproduced the mesh; a failed timing shows as a negative time
    printf("paired-sublift%s,%s,%u,%u,stream,,%zu,,%.3f,,,%d\n", suffix, name, m.nv, m.nf, sl.size(), sMs, slWhy.empty());
    fflush(stdout);
    if (dMs < 0 && slWhy.empty()) fprintf(stderr, "bx_draco: %s: the paired timing failed\n", name);
    bad |= sMs < 0;
  }
  return bad;
}

// Decodes a .drc written by draco_encoder and checks it against the triangulated mesh.
int checkDrc(const char *name, const bn_Mesh &m, const char *drc) {
  std::vector<char> buf;
  if (!readFile(drc, &buf)) return 1;
  Job j;
  j.data = buf.data();
  j.size = buf.size();
  const Reference ref = makeReference(m);
  std::string why = decodeOnce(&j) ? "Draco decode failed" : verify(*j.decoded, ref, false);
  printf("draco-cli,%s,%u,%u,edgebreaker,10,%zu,,,,,%d\n", name, m.nv, m.nf, buf.size(), why.empty() ? 1 : 0);
  if (!why.empty()) fprintf(stderr, "bx_draco: %s: draco_encoder output not lossless: %s\n", drc, why.c_str());
  return why.empty() ? 0 : 1;
}

// --- self test: the verifier must accept Draco's output and reject altered meshes ---------------
int g_pass = 0, g_fail = 0;
void check(bool ok, const char *what) {
  if (ok) g_pass++;
  else { g_fail++; fprintf(stderr, "CHECK failed: %s\n", what); }
}

// A closed quad mesh: an n x n grid on each of the 6 cube faces, with integer jitter.
bn_Mesh cubeMesh(int n, bool triangles) {
  std::vector<std::array<int32_t, 3>> vs;
  std::unordered_map<uint64_t, uint32_t> id;
  std::vector<uint32_t> fs{0}, fi;
  auto vert = [&](int x, int y, int z) {
    const uint64_t k = ((uint64_t)x << 42) | ((uint64_t)y << 21) | (uint64_t)z;
    auto it = id.find(k);
    if (it != id.end()) return it->second;
    const uint32_t v = (uint32_t)vs.size();
    vs.push_back({x * 100 + (int)(k * 2654435761u % 37) - 18, y * 100 - 5000, z * 100 + (x * y) % 11});
    id[k] = v;
    return v;
  };
  for (int axis = 0; axis < 3; axis++)
    for (int side = 0; side < 2; side++)
      for (int a = 0; a < n; a++)
        for (int b = 0; b < n; b++) {
          int q[4][3];
          const int da[4] = {0, 1, 1, 0}, db[4] = {0, 0, 1, 1};
          for (int k = 0; k < 4; k++) {
            const int kk = side ? k : 3 - k;  // outward orientation
            q[k][axis] = side * n;
            q[k][(axis + 1) % 3] = a + da[kk];
            q[k][(axis + 2) % 3] = b + db[kk];
          }
          uint32_t c[4];
          for (int k = 0; k < 4; k++) c[k] = vert(q[k][0], q[k][1], q[k][2]);
          if (triangles) {
            fi.insert(fi.end(), {c[0], c[1], c[2]});
            fs.push_back((uint32_t)fi.size());
            fi.insert(fi.end(), {c[0], c[2], c[3]});
          } else {
            fi.insert(fi.end(), {c[0], c[1], c[2], c[3]});
          }
          fs.push_back((uint32_t)fi.size());
        }
  bn_Mesh m;
  m.nv = (uint32_t)vs.size();
  m.nf = (uint32_t)fs.size() - 1;
  m.pos = (int32_t *)malloc(sizeof(int32_t) * 3 * m.nv);
  m.faceStart = (uint32_t *)malloc(sizeof(uint32_t) * fs.size());
  m.faceIdx = (uint32_t *)malloc(sizeof(uint32_t) * fi.size());
  for (uint32_t i = 0; i < m.nv; i++) std::copy(vs[i].begin(), vs[i].end(), m.pos + 3 * i);
  std::copy(fs.begin(), fs.end(), m.faceStart);
  std::copy(fi.begin(), fi.end(), m.faceIdx);
  return m;
}

std::string roundTrip(const bn_Mesh &m, const Reference &ref, bool polygons, int cl) {
  std::unique_ptr<draco::Mesh> dm = buildMesh(m, polygons);
  Job j;
  j.mesh = dm.get();
  j.level = cl;
  if (encodeOnce(&j)) return "encode failed";
  j.data = j.out.data();
  j.size = j.out.size();
  if (decodeOnce(&j)) return "decode failed";
  return verify(*j.decoded, ref, polygons);
}

int selfTest(void) {
  bn_Mesh q = cubeMesh(6, false), t = cubeMesh(6, true);
  const Reference rq = makeReference(q), rt = makeReference(t);
  check(rq.hasPolygons && !rt.hasPolygons, "quad mesh detected as polygonal");
  for (int cl : {0, 5, 10}) {
    check(roundTrip(q, rq, false, cl).empty(), "quad mesh triangulated round trip");
    const std::string why = roundTrip(q, rq, true, cl);
    if (!why.empty()) fprintf(stderr, "-cl %d: %s\n", cl, why.c_str());
    check(why.empty(), "quad mesh polygon round trip");
    check(roundTrip(t, rt, false, cl).empty(), "triangle mesh round trip");
  }
  // The triangulated cube and the quad cube share the triangle soup.
  check(rq.tris.rec == rt.tris.rec, "fan triangulation of quads equals the triangle mesh");
  // Altered inputs must be rejected: one coordinate, one face's orientation, one diagonal.
  bn_Mesh a = cubeMesh(6, false);
  a.pos[3 * 7 + 1] += 1;
  check(!roundTrip(a, rq, true, 10).empty(), "moved vertex rejected");
  check(!roundTrip(a, rq, false, 10).empty(), "moved vertex rejected (tri)");
  bn_Mesh b = cubeMesh(6, false);
  std::swap(b.faceIdx[1], b.faceIdx[3]);  // face 0 reversed
  check(!roundTrip(b, rq, true, 10).empty(), "reversed face rejected");
  bn_Mesh c = cubeMesh(6, false);
  std::rotate(c.faceIdx + 4, c.faceIdx + 5, c.faceIdx + 8);  // face 1 rotated: other diagonal
  check(roundTrip(c, rq, true, 10).empty(), "rotated quad accepted as polygon");
  check(!roundTrip(c, rq, false, 10).empty(), "rotated quad changes the triangulation");
  check(!roundTrip(t, rq, true, 10).empty(), "triangles are not quads");
  // Two vertices at one position: the verifier falls back to matching value indices.
  bn_Mesh d = cubeMesh(6, true);
  std::copy(d.pos + 3 * 5, d.pos + 3 * 5 + 3, d.pos + 3 * 9);
  const Reference rd = makeReference(d);
  check(!rd.distinct && rq.distinct, "coincident vertices detected");
  check(roundTrip(d, rd, false, 10).empty(), "coincident vertices round trip (triangles)");
  check(!roundTrip(t, rd, false, 10).empty(), "coincident vertex reference rejects the original");
  bn_free(&d);
  // PLY write/read round trip.
  char path[] = "/tmp/bx_draco_selftest_XXXXXX";
  const int fd = mkstemp(path);
  if (fd >= 0) close(fd);
  check(fd >= 0 && bn_writePly(path, &q, "selftest") == 0, "write PLY");
  bn_Mesh r;
  char err[256];
  check(bn_readPly(path, &r, err, sizeof err) == 0 && r.nv == q.nv && r.nf == q.nf &&
            !memcmp(r.pos, q.pos, 12 * (size_t)q.nv) && !memcmp(r.faceStart, q.faceStart, 4 * ((size_t)q.nf + 1)) &&
            !memcmp(r.faceIdx, q.faceIdx, 4 * (size_t)q.faceStart[q.nf]),
        "read back PLY");
  bn_free(&r);
  FILE *f = fopen(path, "wb");
  if (f) {
    fputs("ply\nformat binary_little_endian 1.0\nelement vertex 1000000\nproperty int x\nproperty int y\n"
          "property int z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n", f);
    fclose(f);
  }
  check(bn_readPly(path, &r, err, sizeof err) != 0, "truncated PLY rejected");
  remove(path);
  for (bn_Mesh *m : {&q, &t, &a, &b, &c}) bn_free(m);
  printf("bx_draco selftest: %d passed, %d failed\n", g_pass, g_fail);
  return g_fail ? 1 : 0;
}

void usage(FILE *f) {
  fprintf(f,
          "usage: bx_draco [options] [NAME=]mesh.ply ...   benchmark Draco on integer PLY meshes (CSV on stdout)\n"
          "       bx_draco --check-drc FILE.drc [NAME=]mesh.ply   verify a draco_encoder output\n"
          "       bx_draco --selftest\n"
          "options: -n RUNS (timed runs, default 10)  -t SECONDS (time budget per measurement, default 1)\n"
          "         -l LIST (levels, e.g. 0-10 or 0,7,10)  -T LIST (levels to time, besides the smallest; others: size only)\n"
          "         --no-poly  --no-mem  --no-header\n"
          "         --pair FILE.slift   instead: Draco best (over -l) and FILE's sl_decompress, decode timed alternately\n");
}

bool parseLevels(const char *s, bool *lv) {
  std::fill(lv, lv + 11, false);
  while (*s) {
    char *e;
    long a = strtol(s, &e, 10), b = a;
    if (e == s) return false;
    s = e;
    if (*s == '-') { b = strtol(s + 1, &e, 10); if (e == s + 1) return false; s = e; }
    if (a < 0 || b > 10 || a > b) return false;
    for (long i = a; i <= b; i++) lv[i] = true;
    if (*s == ',') s++;
    else if (*s) return false;
  }
  return true;
}

}  // namespace

int main(int argc, char **argv) {
  Opts o;
  bool header = true;
  const char *drc = nullptr, *pair = nullptr;
  int i = 1;
  for (; i < argc && argv[i][0] == '-'; i++) {
    const std::string a = argv[i];
    if (a == "--selftest") return selfTest();
    if (a == "-h" || a == "--help") { usage(stdout); return 0; }
    if (a == "--no-poly") o.poly = false;
    else if (a == "--no-mem") o.mem = false;
    else if (a == "--no-header") header = false;
    else if (a == "-n" && i + 1 < argc) o.runs = std::max(1, atoi(argv[++i]));
    else if (a == "-t" && i + 1 < argc) o.budget = atof(argv[++i]);
    else if (a == "-l" && i + 1 < argc) {
      if (!parseLevels(argv[++i], o.levels)) { fprintf(stderr, "bx_draco: bad level list '%s'\n", argv[i]); return 2; }
    } else if (a == "-T" && i + 1 < argc) {
      if (!parseLevels(argv[++i], o.timed)) { fprintf(stderr, "bx_draco: bad level list '%s'\n", argv[i]); return 2; }
    } else if (a == "--check-drc" && i + 1 < argc) drc = argv[++i];
    else if (a == "--pair" && i + 1 < argc) pair = argv[++i];
    else { usage(stderr); return 2; }
  }
  if (i == argc) { usage(stderr); return 2; }
  if (header) printf("codec,mesh,V,F,scheme,level,bytes,enc_ms,dec_ms,enc_kib,dec_kib,verified\n");
  int bad = 0;
  for (; i < argc; i++) {
    std::string arg = argv[i], name, path = arg;
    const size_t eq = arg.find('=');
    if (eq != std::string::npos) { name = arg.substr(0, eq); path = arg.substr(eq + 1); }
    else {
      name = arg.substr(arg.find_last_of('/') + 1);
      if (name.size() > 4 && name.compare(name.size() - 4, 4, ".ply") == 0) name.resize(name.size() - 4);
    }
    bn_Mesh m;
    char err[512];
    if (bn_readPly(path.c_str(), &m, err, sizeof err)) { fprintf(stderr, "bx_draco: %s\n", err); bad++; continue; }
    bad += drc ? checkDrc(name.c_str(), m, drc) : pair ? benchPaired(name.c_str(), m, o, pair) : benchMesh(name.c_str(), m, o);
    bn_free(&m);
  }
  return bad ? 1 : 0;
}
