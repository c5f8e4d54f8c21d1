// mesh_gltf.cpp -- glTF 2.0 in and out for mesh_Mesh (mesh_gltf.h) on top of Debian's libtinygltf: tinygltf
// parses and writes the container; every accessor is bounds-checked here before it is read.
#include "mesh_gltf.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cfloat>
#include <climits>
#include <cstring>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <sys/stat.h>

namespace {

// Images are not geometry: skip decoding them (and whatever a hostile image would do to a decoder).
bool skipImage(tinygltf::Image *, const int, std::string *, std::string *, int, int, const unsigned char *, int, void *) {
  return true;
}

// External buffer files of a .gltf: only regular files inside the .gltf's directory (no absolute paths, no
// "..", no symlinks out of it, no devices or pipes that would never end), at most 1 GB each. user: the
// directory's real path, or "" (no external files at all).
bool insideBase(const std::string &path, const std::string &base) {
  if (base.empty()) return false;
  char *real = realpath(path.c_str(), nullptr);
  if (!real) return false;
  const std::string r = real;
  free(real);
  struct stat st;
  return r.compare(0, base.size() + 1, base + "/") == 0 && stat(r.c_str(), &st) == 0 && S_ISREG(st.st_mode) &&
         st.st_size <= (1 << 30);
}
// The rest of f into out, stopping once it holds more than `limit` bytes (the caller refuses that); false on a
// read error.
bool readRest(FILE *f, std::vector<unsigned char> *out, size_t limit) {
  unsigned char tmp[65536];
  size_t n;
  out->clear();
  while (out->size() <= limit && (n = fread(tmp, 1, sizeof tmp, f)) > 0) out->insert(out->end(), tmp, tmp + n);
  return !ferror(f);
}
bool fsExists(const std::string &path, void *user) { return insideBase(path, *static_cast<std::string *>(user)); }
std::string fsExpand(const std::string &path, void *) { return path; }
bool fsRead(std::vector<unsigned char> *out, std::string *err, const std::string &path, void *user) {
  if (!insideBase(path, *static_cast<std::string *>(user))) {
    if (err) *err += "buffer file " + path + " is not a regular file beside the .gltf (or is over 1 GB)\n";
    return false;
  }
  FILE *f = fopen(path.c_str(), "rb");
  if (!f) return false;
  const bool ok = readRest(f, out, 1u << 30) && out->size() <= (1u << 30);
  fclose(f);
  return ok;
}
bool fsWrite(std::string *, const std::string &, const std::vector<unsigned char> &, void *) { return false; }

// One accessor's elements, checked against its buffer view and buffer.
struct View {
  const unsigned char *base = nullptr;
  size_t stride = 0, count = 0;
  int type = 0; // component type
};

// "" if accessor ai can be read as `comps` components of one of the allowed types, else the reason.
std::string viewOf(const tinygltf::Model &md, int ai, int comps, const int *types, int ntypes, View *v) {
  if (ai < 0 || (size_t)ai >= md.accessors.size()) return "accessor " + std::to_string(ai) + " does not exist";
  const tinygltf::Accessor &a = md.accessors[(size_t)ai];
  const std::string name = "accessor " + std::to_string(ai);
  if (a.sparse.isSparse) return name + " is sparse (not supported)";
  if ((comps == 3 && a.type != TINYGLTF_TYPE_VEC3) || (comps == 1 && a.type != TINYGLTF_TYPE_SCALAR))
    return name + (comps == 3 ? " is not VEC3" : " is not SCALAR");
  bool typeOk = false;
  for (int i = 0; i < ntypes; i++) typeOk |= a.componentType == types[i];
  if (!typeOk) return name + " has component type " + std::to_string(a.componentType) + " (not supported here)";
  if (a.count == 0) { // nothing to read: no pointer arithmetic on offsets nobody checked
    *v = View();
    v->type = a.componentType;
    return "";
  }
  if (a.bufferView < 0 || (size_t)a.bufferView >= md.bufferViews.size()) return name + " has no buffer view";
  const tinygltf::BufferView &bv = md.bufferViews[(size_t)a.bufferView];
  if (bv.buffer < 0 || (size_t)bv.buffer >= md.buffers.size()) return name + ": buffer view without a buffer";
  const size_t bufSize = md.buffers[(size_t)bv.buffer].data.size();
  const size_t elem = (size_t)comps * (size_t)tinygltf::GetComponentSizeInBytes((uint32_t)a.componentType);
  const size_t stride = bv.byteStride ? bv.byteStride : elem;
  if (stride < elem || stride > 252) return name + ": byte stride " + std::to_string(stride) + " outside the element size..252";
  // offsets and lengths come from the file: compared without sums that could wrap
  if (bv.byteOffset > bufSize || bv.byteLength > bufSize - bv.byteOffset) return name + ": buffer view beyond its buffer";
  const size_t room = bv.byteLength; // bytes of the view after its start
  if (a.byteOffset > room || a.count > ((size_t)1 << 32) || elem > room - a.byteOffset ||
      (uint64_t)(a.count - 1) * stride > room - a.byteOffset - elem)
    return name + ": " + std::to_string(a.count) + " elements do not fit in its buffer view";
  const size_t start = bv.byteOffset + a.byteOffset;
  v->base = md.buffers[(size_t)bv.buffer].data.data() + start;
  v->stride = stride;
  v->count = a.count;
  v->type = a.componentType;
  return "";
}

uint32_t indexAt(const View &v, size_t i) {
  const unsigned char *p = v.base + i * v.stride;
  if (v.type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) return p[0];
  if (v.type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) { uint16_t x; memcpy(&x, p, 2); return x; }
  uint32_t x;
  memcpy(&x, p, 4);
  return x;
}

int fail(mesh_Err *err, int code, const std::string &why) { return mesh_fail(err, code, "%s", why.c_str()); }

// The quantization a file from mesh_writeGltf carries in its mesh's extras, if any.
bool readQuant(const tinygltf::Model &md, double origin[3], double *step) {
  if (md.meshes.size() != 1) return false; // what this writer makes: the grid of that one mesh
  const tinygltf::Value &x = md.meshes[0].extras;
  if (!x.IsObject() || !x.Has("sublift")) return false;
  const tinygltf::Value &q = x.Get("sublift");
  if (!q.IsObject() || !q.Has("origin") || !q.Has("step")) return false;
  const tinygltf::Value &o = q.Get("origin"), &s = q.Get("step");
  if (!o.IsArray() || o.ArrayLen() != 3 || !s.IsNumber()) return false;
  for (int c = 0; c < 3; c++) {
    if (!o.Get(c).IsNumber() || !std::isfinite(o.Get(c).GetNumberAsDouble())) return false;
    origin[c] = o.Get(c).GetNumberAsDouble();
  }
  *step = s.GetNumberAsDouble();
  return std::isfinite(*step) && *step > 0;
}

int readModel(mesh_Mesh *m, const tinygltf::Model &md, mesh_Err *err) {
  std::vector<double> pos;
  std::vector<uint32_t> idx;
  std::map<int, std::pair<size_t, size_t>> seen; // POSITION accessor -> (first vertex, count): shared, read once
  // Every element read needs a byte of some buffer unless the file references its data again and again (a
  // small file could then ask for gigabytes): corners plus vertices read may not exceed the buffers' bytes.
  uint64_t budget = 0, used = 0;
  for (const tinygltf::Buffer &b : md.buffers) budget += b.data.size();
  static const int kFloat[] = {TINYGLTF_COMPONENT_TYPE_FLOAT};
  static const int kIndex[] = {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                               TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT};
  for (size_t mi = 0; mi < md.meshes.size(); mi++)
    for (size_t pi = 0; pi < md.meshes[mi].primitives.size(); pi++) {
      const tinygltf::Primitive &p = md.meshes[mi].primitives[pi];
      const std::string where = "mesh " + std::to_string(mi) + " primitive " + std::to_string(pi);
      if (p.mode != TINYGLTF_MODE_TRIANGLES && p.mode != -1)
        return fail(err, MESH_ERR_FORMAT, where + ": mode " + std::to_string(p.mode) + " (only triangles are supported)");
      const auto at = p.attributes.find("POSITION");
      if (at == p.attributes.end()) return fail(err, MESH_ERR_FORMAT, where + " has no POSITION");
      View pv, iv;
      std::string why = viewOf(md, at->second, 3, kFloat, 1, &pv);
      if (!why.empty()) return fail(err, MESH_ERR_FORMAT, where + ": " + why);
      const auto again = seen.find(at->second);
      const size_t base = again != seen.end() ? again->second.first : pos.size() / 3;
      if (again == seen.end()) {
        if (pv.count > MESH_MAX_VERTICES - base)
          return fail(err, MESH_ERR_LIMIT, "more than " + std::to_string(MESH_MAX_VERTICES) + " vertices");
        used += pv.count;
        for (size_t i = 0; i < pv.count; i++) {
          float f[3];
          memcpy(f, pv.base + i * pv.stride, sizeof f);
          for (int c = 0; c < 3; c++) {
            if (!std::isfinite(f[c])) return fail(err, MESH_ERR_FORMAT, where + ": a position is not finite");
            pos.push_back(f[c]);
          }
        }
        seen[at->second] = {base, pv.count};
      }
      size_t n = pv.count;
      if (p.indices < -1) return fail(err, MESH_ERR_FORMAT, where + ": indices " + std::to_string(p.indices));
      if (p.indices >= 0) {
        why = viewOf(md, p.indices, 1, kIndex, 3, &iv);
        if (!why.empty()) return fail(err, MESH_ERR_FORMAT, where + ": " + why);
        n = iv.count;
      }
      if (n % 3) return fail(err, MESH_ERR_FORMAT, where + ": " + std::to_string(n) + " corners are not whole triangles");
      if (n / 3 > MESH_MAX_FACES - idx.size() / 3)
        return fail(err, MESH_ERR_LIMIT, "more than " + std::to_string(MESH_MAX_FACES) + " faces");
      if ((used += n) > budget)
        return fail(err, MESH_ERR_LIMIT, "the primitives read " + std::to_string(used) + " elements from " +
                                             std::to_string(budget) + " buffer bytes (data referenced again and again)");
      for (size_t i = 0; i < n; i++) {
        const uint32_t k = p.indices >= 0 ? indexAt(iv, i) : (uint32_t)i;
        if (k >= pv.count)
          return fail(err, MESH_ERR_INVALID, where + ": index " + std::to_string(k) + " beyond its " +
                                                 std::to_string(pv.count) + " vertices");
        idx.push_back((uint32_t)base + k);
      }
    }
  if (pos.empty() || idx.empty()) return fail(err, MESH_ERR_FORMAT, "no triangles in the file");
  const uint32_t nv = (uint32_t)(pos.size() / 3), nf = (uint32_t)(idx.size() / 3);
  bool integral = true;
  for (double x : pos) integral &= x == std::floor(x) && std::fabs(x) <= (double)LIFT_MAX_COORD;
  m->nv = nv;
  m->nf = nf;
  m->faceStart = (uint32_t *)malloc(((size_t)nf + 1) * sizeof *m->faceStart);
  m->faceIdx = (uint32_t *)malloc(idx.size() * sizeof *m->faceIdx);
  if (integral) m->ipos = (int32_t *)malloc(pos.size() * sizeof *m->ipos);
  else m->fpos = (double *)malloc(pos.size() * sizeof *m->fpos);
  if (!m->faceStart || !m->faceIdx || (!m->ipos && !m->fpos)) {
    mesh_free(m);
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory reading %u vertices", nv);
  }
  for (uint32_t f = 0; f <= nf; f++) m->faceStart[f] = 3 * f;
  memcpy(m->faceIdx, idx.data(), idx.size() * sizeof *m->faceIdx);
  for (size_t i = 0; i < pos.size(); i++)
    if (integral) m->ipos[i] = (int32_t)pos[i];
    else m->fpos[i] = pos[i];
  if (integral) m->hasQuant = readQuant(md, m->origin, &m->step);
  return MESH_OK;
}

// Both readers: bytes in memory; baseDir resolves a .gltf's relative buffer files. Messages start with "glTF:", as
// mesh_read's start with the format's name.
int readBytes(mesh_Mesh *m, const unsigned char *buf, size_t n, const std::string &baseDir, mesh_Err *err) {
  const char *name = "glTF";
  memset(m, 0, sizeof *m);
  if (n > 0x7fffffffu) return mesh_fail(err, MESH_ERR_LIMIT, "%s: larger than 2 GB", name);
  const bool binary = n >= 4 && !memcmp(buf, "glTF", 4);
  try {
    tinygltf::TinyGLTF g;
    g.SetImageLoader(skipImage, nullptr);
    char *rb = baseDir.empty() ? nullptr : realpath(baseDir.c_str(), nullptr);
    std::string base = rb ? rb : "";
    free(rb);
    g.SetFsCallbacks(tinygltf::FsCallbacks{fsExists, fsExpand, fsRead, fsWrite, &base});
    tinygltf::Model md;
    std::string e, w;
    const bool ok = binary ? g.LoadBinaryFromMemory(&md, &e, &w, buf, (unsigned)n, baseDir)
                           : g.LoadASCIIFromString(&md, &e, &w, (const char *)buf, (unsigned)n, baseDir);
    if (!ok) {
      while (!e.empty() && (e.back() == '\n' || e.back() == '\r')) e.pop_back();
      return mesh_fail(err, MESH_ERR_FORMAT, "%s: not readable: %s", name,
                       e.empty() ? "(no reason given)" : e.substr(0, e.find('\n')).c_str());
    }
    const int rc = readModel(m, md, err);
    if (rc < 0) {
      mesh_free(m);
      const std::string why = err ? err->msg : "";
      return mesh_fail(err, rc, "%s: %s", name, why.c_str());
    }
    return MESH_OK;
  } catch (const std::bad_alloc &) {
    mesh_free(m);
    return mesh_fail(err, MESH_ERR_MEMORY, "%s: out of memory", name);
  } catch (const std::exception &x) {
    mesh_free(m);
    return mesh_fail(err, MESH_ERR_FORMAT, "%s: not readable: %s", name, x.what());
  }
}

}  // namespace

extern "C" int mesh_readGltf(mesh_Mesh *m, const char *path, mesh_Err *err) {
  memset(m, 0, sizeof *m);
  FILE *f = fopen(path, "rb");
  if (!f) return mesh_fail(err, MESH_ERR_IO, "cannot open %s: %s", path, strerror(errno));
  std::vector<unsigned char> buf;
  const bool bad = !readRest(f, &buf, 0x7fffffffu); // readBytes refuses anything longer
  fclose(f);
  if (bad) return mesh_fail(err, MESH_ERR_IO, "cannot read %s", path);
  const std::string p = path;
  const size_t slash = p.find_last_of('/');
  return readBytes(m, buf.data(), buf.size(), slash == std::string::npos ? "." : slash ? p.substr(0, slash) : "/", err);
}

extern "C" int mesh_readGltfMem(mesh_Mesh *m, const void *buf, size_t n, const char *baseDir, mesh_Err *err) {
  return readBytes(m, static_cast<const unsigned char *>(buf), n, baseDir ? baseDir : ".", err);
}

extern "C" int mesh_writeGltf(const mesh_Mesh *m, const char *path, mesh_Err *err) {
  if (!m || (!m->ipos && !m->fpos) || !m->nf) return mesh_fail(err, MESH_ERR_PARAM, "nothing to write");
  try {
    size_t ntri = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
      const uint32_t d = m->faceStart[f + 1] - m->faceStart[f];
      if (d < 3) return mesh_fail(err, MESH_ERR_INVALID, "face %u has %u corners", f, d);
      ntri += d - 2;
    }
    std::vector<float> pos(3 * (size_t)m->nv);
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < pos.size(); i++) {
      if (m->ipos && (m->ipos[i] > LIFT_MAX_COORD || m->ipos[i] < -LIFT_MAX_COORD))
        return mesh_fail(err, MESH_ERR_LIMIT, "coordinate %d is beyond 2^24: float32 cannot hold it exactly", m->ipos[i]);
      if (m->fpos && !(std::fabs(m->fpos[i]) <= FLT_MAX))
        return mesh_fail(err, MESH_ERR_LIMIT, "coordinate %g does not fit float32", m->fpos[i]);
      pos[i] = m->ipos ? (float)m->ipos[i] : (float)m->fpos[i];
      lo[i % 3] = std::min(lo[i % 3], pos[i]);
      hi[i % 3] = std::max(hi[i % 3], pos[i]);
    }
    std::vector<uint32_t> idx;
    idx.reserve(3 * ntri);
    for (uint32_t f = 0; f < m->nf; f++) {
      const uint32_t *c = m->faceIdx + m->faceStart[f], d = m->faceStart[f + 1] - m->faceStart[f];
      for (uint32_t t = 1; t + 1 < d; t++) idx.insert(idx.end(), {c[0], c[t], c[t + 1]});
    }
    tinygltf::Model md;
    tinygltf::Buffer buf;
    buf.data.resize(pos.size() * sizeof(float) + idx.size() * sizeof(uint32_t));
    memcpy(buf.data.data(), pos.data(), pos.size() * sizeof(float));
    memcpy(buf.data.data() + pos.size() * sizeof(float), idx.data(), idx.size() * sizeof(uint32_t));
    md.buffers.push_back(std::move(buf));
    tinygltf::BufferView pv, iv;
    pv.buffer = iv.buffer = 0;
    pv.byteLength = pos.size() * sizeof(float);
    pv.target = TINYGLTF_TARGET_ARRAY_BUFFER;
    iv.byteOffset = pv.byteLength;
    iv.byteLength = idx.size() * sizeof(uint32_t);
    iv.target = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
    md.bufferViews = {pv, iv};
    tinygltf::Accessor pa, ia;
    pa.bufferView = 0;
    pa.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    pa.count = m->nv;
    pa.type = TINYGLTF_TYPE_VEC3;
    pa.minValues = {lo[0], lo[1], lo[2]};
    pa.maxValues = {hi[0], hi[1], hi[2]};
    ia.bufferView = 1;
    ia.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    ia.count = idx.size();
    ia.type = TINYGLTF_TYPE_SCALAR;
    md.accessors = {pa, ia};
    tinygltf::Primitive prim;
    prim.attributes["POSITION"] = 0;
    prim.indices = 1;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    tinygltf::Mesh mesh;
    mesh.primitives.push_back(prim);
    tinygltf::Node node;
    node.mesh = 0;
    if (m->ipos && m->hasQuant) { // viewers show true positions; the extras give the grid back exactly
      node.translation = {m->origin[0], m->origin[1], m->origin[2]};
      node.scale = {m->step, m->step, m->step};
      tinygltf::Value::Object q;
      q["origin"] = tinygltf::Value(tinygltf::Value::Array{tinygltf::Value(m->origin[0]), tinygltf::Value(m->origin[1]),
                                                           tinygltf::Value(m->origin[2])});
      q["step"] = tinygltf::Value(m->step);
      tinygltf::Value::Object x;
      x["sublift"] = tinygltf::Value(q);
      mesh.extras = tinygltf::Value(x);
    }
    md.meshes.push_back(mesh);
    md.nodes.push_back(node);
    tinygltf::Scene scene;
    scene.nodes.push_back(0);
    md.scenes.push_back(scene);
    md.defaultScene = 0;
    md.asset.version = "2.0";
    md.asset.generator = "sublift";
    const size_t n = strlen(path);
    const bool binary = n >= 4 && path[n - 4] == '.' && (path[n - 3] | 0x20) == 'g' && (path[n - 2] | 0x20) == 'l' &&
                        (path[n - 1] | 0x20) == 'b';
    tinygltf::TinyGLTF g;
    std::ostringstream os; // to memory, then written here: tinygltf does not report a failed file write
    if (!g.WriteGltfSceneToStream(&md, os, !binary, binary)) return mesh_fail(err, MESH_ERR_IO, "cannot encode %s", path);
    const std::string bytes = os.str();
    FILE *f = fopen(path, "wb");
    if (!f) return mesh_fail(err, MESH_ERR_IO, "cannot create %s: %s", path, strerror(errno));
    const size_t put = fwrite(bytes.data(), 1, bytes.size(), f);
    if (fclose(f) != 0 || put != bytes.size()) return mesh_fail(err, MESH_ERR_IO, "cannot write %s", path);
    return MESH_OK;
  } catch (const std::bad_alloc &) {
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory writing %s", path);
  } catch (const std::exception &x) {
    return mesh_fail(err, MESH_ERR_IO, "cannot write %s: %s", path, x.what());
  }
}
