#!/usr/bin/env python3
"""slift_spec.py -- an independent, educational reader of sublift streams (.slft / .slift).

Written from the specification: docs/FORMAT.md, and docs/SCHEMES.md where FORMAT.md defers to it for the base
scales sigma_0 (SCHEMES.md 0.3, 0.5, 4.1, 5, 6.1 and 6.3). Every rule here is one the text states (where the
text and the C decoder were found to disagree, the text was made precise); nothing is imported from the C code.
Python 3, standard library only. In the spirit of zstd's educational decoder: clarity over speed, one function
per section of FORMAT.md, section names in the comments.

What it does, in stream order (tests/sh_spec.sh compares its output with the C decoder's, tests/spec_dump.c):
  - Header: parses it and makes every check FORMAT.md lists, in the order listed, with the error it names.
  - Frame: the frame-size bound, then every block's framing (Size varint, Mode, Block_CRC).
  - Entropy coding: the range decoder, adaptive bits, bypass bits, the UInt / SInt binarization.
  - Base_Block, coded and raw: the connectivity (canonical vertex numbering, gates, pred/succ lists), the
    checks of the base mesh that need no refinement (degrees, oriented 2-manifold, used vertices, closed for
    Doo-Sabin, the hierarchy's counts against the header's), then the base coefficients with predict(s).
    predict(s) needs sigma_0, the base scales of the stream's plan (SCHEMES.md 0.5). This reader derives
    sigma_0 where it is a function of the base mesh and the scheme list alone: every step above step 0 keeps
    sigma constant over its coarse slots (linear, cubic, quintic, interp-quad, interp-tri, interp-dual) and
    step 0 is any scheme (its sigma_C then follows from the base connectivity: Loop's beta_v, Catmull-Clark's
    c_v, Doo-Sabin's designated tau). Otherwise (a scale-tracked scheme, loop / cc / ds, on a step above 0)
    sigma_0 depends on the refinement hierarchy; the reader says so and decodes the connectivity only
    (in raw mode the coefficients are stored and always read).
  - Level_Block[j]: framing, CRC, Mode, the raw payload size and coefficient range, the predictor byte's
    nibbles and the coded payload's shear flag and form (its first one or two bypass bits).
    OUT OF SCOPE: decoding the residuals of the level blocks. Their context model (FORMAT.md Coefficients,
    Normal shear, Rounding offsets) needs the neighbour structure of the refinement hierarchy (FORMAT.md
    Hierarchy numbering) and the synthesized values of the coarser level, i.e. every scheme's synthesis
    (SCHEMES.md); this reader does not build the hierarchy. Nor does it check that the plan of the Scheme list
    is buildable over the hierarchy (the per-scheme checks of SCHEMES.md).
  - Order_Block: decoded in full (coded and raw), with its checks; the rotation bound uses the degrees of the
    finest faces, which follow from the base mesh and the Hierarchy numbering without building the hierarchy.

Output (stdout), one item per line; lines starting with '#' are comments (what was read, notes), the others
are data lines that tests/spec_dump.c prints the same way from the C decoder:
  base V F                 the base mesh: V vertices, F faces
  face i0 i1 ...           each base face, corners in order (F lines)
  coef x y z               each base vertex's true-scale preview coef / sigma_0 (binary64, printed %.17g)
                           (V lines; only where the coefficients were decoded)
  order V F                the Order_Block: V_L vertices, F_L faces
  vslot i s                input vertex i is hierarchy slot s (V_L lines)
  fslot j f r              input face j is finest face f with rotation r (F_L lines)
  end ok                   the frame is complete and nothing trails it
  error SL_ERR_...         the first violation found (its reason follows on a '#' line); exit status 1

Usage: slift_spec.py [--max-vertices N] [--raw-copy OUT [--relabel]] STREAM
  --max-vertices N  the decoder's vertex limit (FORMAT.md Header: limits), default 2^26
  --raw-copy OUT    also write the stream to OUT with its Base_Block (when its coefficients were decoded)
                    and Order_Block stored raw (Mode 1), everything else byte for byte: a conformance aid
  --relabel         with --raw-copy: number the base vertices in reverse in the raw Base_Block (raw mode
                    takes the indices as stored: the stream stays valid)
"""
import math
import struct
import sys
import zlib

# ---- errors (FORMAT.md Conventions) ----------------------------------------------------------------------


class StreamError(Exception):
    def __init__(self, name, why):
        Exception.__init__(self, why)
        self.name = name
        self.why = why


def corrupt(why):
    raise StreamError('SL_ERR_CORRUPT', why)


def truncated(why):
    raise StreamError('SL_ERR_TRUNCATED', why)


# ---- constants -------------------------------------------------------------------------------------------
MAGIC = b'SLFT'
VERSION = 6
MAX_LEVELS = 12
MAX_DEGREE = 64
MAX_COEF = 1 << 30
HIER_MAX_VERTICES = 1 << 28       # FORMAT.md Header: "(sublift: or 2^28 vertices, or 2^30 - 1 corners)"
HIER_MAX_CORNERS = (1 << 30) - 1
TOPOLOGIES = {1: 'quad', 2: 'tri', 3: 'dual'}
# FORMAT.md Schemes: id -> (name, topology)
SCHEMES = {1: ('linear', 1), 2: ('cubic', 1), 3: ('quintic', 1), 4: ('loop', 2), 5: ('cc', 1), 6: ('ds', 3),
           7: ('interp-quad', 1), 8: ('interp-tri', 2), 9: ('interp-dual', 3)}


def u32(b, at):
    return struct.unpack_from('<I', b, at)[0]


def i32(b, at):
    return struct.unpack_from('<i', b, at)[0]


def crc32(b):
    # ISO-HDLC, the zlib CRC: reflected 0xEDB88320, initial value and final xor 0xFFFFFFFF
    return zlib.crc32(b) & 0xFFFFFFFF


def read_varint(b, at):
    """FORMAT.md Conventions: unsigned LEB128, at most 5 bytes, value < 2^32, minimal length.
    Returns (value, next position); TRUNCATED if the input ends inside it."""
    x = 0
    for i in range(5):
        if at + i >= len(b):
            truncated('varint at byte %d: the input ends inside it' % at)
        c = b[at + i]
        if i == 4 and c > 0x0F:
            corrupt('varint at byte %d: value of 2^32 or more' % at)
        x |= (c & 0x7F) << (7 * i)
        if not c & 0x80:
            if i > 0 and c == 0:
                corrupt('varint at byte %d: not of minimal length' % at)
            return x, at + i + 1
    corrupt('varint at byte %d: longer than 5 bytes' % at)


# ---- Entropy coding (FORMAT.md Entropy coding) -----------------------------------------------------------
RATE_LIMIT = (1 << 6) - 2         # rate 6 (ENT_RATE) for every model of the format: n stops at 62


class Bit:
    """Adaptive bit model: p = probability of 0 in 1/65536, n = updates so far."""
    __slots__ = ('p', 'n')

    def __init__(self):
        self.p = 32768
        self.n = 0


class IntModel:
    """UInt / SInt model: bits zero, sign, cls[0..15] and mant[k][0..2] for k = 1..15."""

    def __init__(self):
        self.zero = Bit()
        self.sign = Bit()
        self.cls = [Bit() for _ in range(16)]
        self.mant = [[Bit() for _ in range(3)] for _ in range(16)]


class RangeDecoder:
    """32-bit range decoder. Bytes past the end read as 0 and are counted (`over`); `bad` records the
    corruption cases of FORMAT.md (code = 2^32 - 1 at the start, a bypass chunk >= 2^k, an escaped class above
    31, an SInt magnitude out of range). Both are checked by finish(), with the exact length."""

    def __init__(self, data):
        self.data = data
        self.pos = 0
        self.over = 0
        self.bad = None
        self.range = 0xFFFFFFFF
        self.code = 0
        for _ in range(4):
            self.code = (self.code << 8) | self.next_byte()
        if self.code == 0xFFFFFFFF:
            self.bad = 'range coder: initial code 2^32 - 1'

    def next_byte(self):
        if self.pos < len(self.data):
            self.pos += 1
            return self.data[self.pos - 1]
        self.over += 1
        return 0

    def normalize(self):
        while self.range < (1 << 24):
            self.code = ((self.code << 8) | self.next_byte()) & 0xFFFFFFFF
            self.range <<= 8

    def bit(self, m):
        bound = (self.range * m.p) >> 16          # exact product, then floor
        if self.code >= bound:
            b = 1
            self.code -= bound
            self.range -= bound
        else:
            b = 0
            self.range = bound
        k = 65536 // (m.n + 2)
        if b:
            m.p -= (m.p * k) >> 16
        else:
            m.p += ((65536 - m.p) * k) >> 16
        m.n = min(m.n + 1, RATE_LIMIT)
        self.normalize()
        return b

    def bypass(self, w):
        v = 0
        while w > 0:
            k = min(16, w)
            w -= k
            self.range >>= k
            c = self.code // self.range
            if c >= (1 << k):
                self.bad = self.bad or 'range coder: bypass chunk out of range'
                c = (1 << k) - 1
            self.code -= c * self.range
            self.normalize()
            v = (v << k) | c
        return v

    def magnitude(self, m):
        k = 0
        while k < 16 and self.bit(m.cls[k]):
            k += 1
        if k == 16:                                # escape: k - 16 in 4 bypass bits, then k bypass bits
            k += self.bypass(4)
            if k > 31:
                self.bad = self.bad or 'range coder: escaped class above 31'
                k = 31
            return (1 << k) | self.bypass(k)
        if k == 0:
            return 1
        b1 = self.bit(m.mant[k][0])
        if k == 1:
            return 2 | b1
        b2 = self.bit(m.mant[k][1 + b1])
        return ((4 | (b1 << 1) | b2) << (k - 2)) | self.bypass(k - 2)

    def uint(self, m):
        if not self.bit(m.zero):
            return 0
        return self.magnitude(m)

    def sint(self, m, sign=None):
        if not self.bit(m.zero):
            return 0
        neg = self.bit(sign if sign is not None else m.sign)
        mag = self.magnitude(m)
        if mag > ((1 << 31) if neg else (1 << 31) - 1):
            self.bad = self.bad or 'range coder: SInt magnitude out of range'
            return 0
        return -mag if neg else mag

    def finish(self, what):
        """A coded payload must be consumed exactly (FORMAT.md Blocks, Entropy coding)."""
        if self.bad:
            corrupt('%s: %s' % (what, self.bad))
        if self.over:
            corrupt('%s: the range coder reads %d bytes past the payload' % (what, self.over))
        if self.pos != len(self.data):
            corrupt('%s: the range coder stops %d bytes before the end of the payload'
                    % (what, len(self.data) - self.pos))


# ---- Header (FORMAT.md Header) ---------------------------------------------------------------------------
class Header:
    pass


def parse_header(b, max_vertices):
    """Every check of FORMAT.md Header, in its order. A check reads only bytes that are present; a field that
    the input ends inside is SL_ERR_TRUNCATED (the first 8 bytes are read as one piece)."""
    h = Header()
    n = len(b)
    if n < 4:
        if b != MAGIC[:n]:
            raise StreamError('SL_ERR_VERSION', 'not a sublift stream (magic)')
        truncated('the input ends inside the header (%d bytes)' % n)
    if b[:4] != MAGIC:
        raise StreamError('SL_ERR_VERSION', 'not a sublift stream (magic %r)' % bytes(b[:4]))
    if n < 8:
        truncated('the input ends inside the header (%d bytes)' % n)
    if b[4] != VERSION:
        raise StreamError('SL_ERR_VERSION', 'format version %d, this reader knows %d' % (b[4], VERSION))
    h.flags, h.topology, h.levels = b[5], b[6], b[7]
    if h.flags & ~3:
        corrupt('reserved Flags bits set (0x%02x)' % h.flags)
    h.has_quant = bool(h.flags & 1)
    h.has_order = bool(h.flags & 2)
    if h.topology not in TOPOLOGIES:
        corrupt('Topology %d' % h.topology)
    if h.levels > MAX_LEVELS:
        corrupt('Levels %d above %d' % (h.levels, MAX_LEVELS))
    at = 8
    h.schemes = []
    for k in range(h.levels):
        if at >= n:
            truncated('the input ends inside the Scheme list')
        s = b[at]
        at += 1
        if s not in SCHEMES:
            corrupt('Scheme[%d] = %d: unknown id' % (k, s))
        if SCHEMES[s][1] != h.topology:
            corrupt('Scheme[%d] = %s does not run on topology %s' % (k, SCHEMES[s][0], TOPOLOGIES[h.topology]))
        h.schemes.append(s)
    h.V, h.F, h.C = [], [], []
    for k in range(h.levels + 1):
        for lst in (h.V, h.F, h.C):
            x, at = read_varint(b, at)
            lst.append(x)
    if h.has_quant:
        if n - at < 32:
            truncated('the input ends inside the Quantization')
        h.origin = struct.unpack_from('<3d', b, at)
        h.step = struct.unpack_from('<d', b, at + 24)[0]
        at += 32
    if n - at < 4:
        truncated('the input ends before Header_CRC')
    if u32(b, at) != crc32(b[:at]):
        corrupt('Header_CRC mismatch')
    at += 4
    h.size = at
    if h.has_quant:
        if not all(math.isfinite(x) for x in h.origin + (h.step,)) or not h.step > 0:
            corrupt('Quantization: origin or step not finite, or step not > 0')
    limit = min(max_vertices, 0xFFFFFFFF)
    for k in range(h.levels + 1):
        V, F, C = h.V[k], h.F[k], h.C[k]
        if V > limit or F > 4 * limit or C > 8 * limit + 64:
            raise StreamError('SL_ERR_LIMIT', 'level %d: counts V=%d F=%d C=%d beyond the limit %d'
                              % (k, V, F, C, limit))
        if V == 0 or F == 0:
            corrupt('level %d: %d vertices, %d faces' % (k, V, F))
        if k > 0 and V <= h.V[k - 1]:
            corrupt('level %d: V_k = %d not above V_(k-1) = %d' % (k, V, h.V[k - 1]))
        if not 3 * F <= C <= 64 * F:
            corrupt('level %d: C_k = %d outside 3 F_k .. 64 F_k (F_k = %d)' % (k, C, F))
        if k > 0 and (F > 3 * V or C > 8 * V):
            corrupt('level %d: F_k = %d or C_k = %d beyond 3 V_k or 8 V_k (V_k = %d)' % (k, F, C, V))
    return h


def frame_bound(h):
    """FORMAT.md Blocks: no frame is longer than this (every block no larger than its raw form)."""
    L = h.levels
    b = h.size + 16 * (L + 3) + h.F[0] + 4 * h.C[0] + 12 * h.V[0] + 12 * h.V[L]
    if h.has_order:
        b += 4 * (h.V[L] + h.F[L]) + h.F[L] + 8
    return b


# ---- Blocks (FORMAT.md Blocks) ---------------------------------------------------------------------------
class Block:
    pass


def take_block(b, at, bound, what):
    """Size varint, Mode, Payload, Block_CRC. A block must be complete before any of it is checked."""
    blk = Block()
    blk.start = at
    if at >= len(b):
        truncated('%s: the frame ends before the block' % what)
    n, p = read_varint(b, at)
    if n > bound:
        corrupt('%s: Size %d above the frame bound %d' % (what, n, bound))
    if len(b) - p < 1 + n + 4:
        truncated('%s: the input ends inside the block (Size %d)' % (what, n))
    if u32(b, p + 1 + n) != crc32(b[p:p + 1 + n]):
        corrupt('%s: Block_CRC mismatch' % what)
    blk.mode = b[p]
    if blk.mode not in (0, 1):
        corrupt('%s: Mode %d' % (what, blk.mode))
    blk.payload = b[p + 1:p + 1 + n]
    blk.end = p + 1 + n + 4
    return blk


# ---- Base_Block: connectivity (FORMAT.md Base_Block) -----------------------------------------------------
class PredSucc:
    """pred(v) / succ(v) over the half-edges of the faces decoded so far, newest first, and which are open."""

    def __init__(self):
        self.lists = ({}, {})             # d = 0: pred, d = 1: succ; vertex -> list, newest first
        self.half_edges = set()

    def open_at(self, d, v, u):
        """open_d(v, u): the u-th open entry among the 64 newest entries of list d of v, or None."""
        for x in self.lists[d].get(v, [])[:64]:
            # pred entry x (half-edge x -> v) is open while v -> x is undecoded; succ entry y while y -> v is
            is_open = ((v, x) if d == 0 else (x, v)) not in self.half_edges
            if is_open:
                if u == 0:
                    return x
                u -= 1
        return None

    def add_face(self, corners):
        n = len(corners)
        for j in range(n):                # corner j -> corner j + 1, put at the front of both lists
            x, y = corners[j], corners[(j + 1) % n]
            self.lists[0].setdefault(y, []).insert(0, x)
            self.lists[1].setdefault(x, []).insert(0, y)
            self.half_edges.add((x, y))


class BaseModels:
    def __init__(self):
        self.degree = IntModel()
        self.prev_index = [IntModel(), IntModel()]
        self.pred_index = IntModel()
        self.succ_index = IntModel()
        self.old_index = IntModel()
        self.coord = [IntModel(), IntModel(), IntModel()]
        self.in_prev = [Bit(), Bit()]
        self.is_new = [Bit(), Bit(), Bit()]
        self.in_pred = Bit()
        self.in_succ = Bit()


def decode_connectivity(rd, bm, V0, F0, C0):
    faces = []
    nxt = 0
    c = 0
    used = 0
    ps = PredSucc()
    for f in range(F0):
        if rd.over:
            corrupt('Base_Block: the range coder reads past the payload (face %d)' % f)
        n = 3 + rd.uint(bm.degree)
        if n > MAX_DEGREE or n > C0 - used:
            corrupt('Base_Block: face %d has degree %d (%d corners of C_0 left)' % (f, n, C0 - used))
        corners = []
        g = 0
        if f > 0 and rd.bit(bm.in_prev[c]):
            u = rd.uint(bm.prev_index[c])
            p = faces[f - 1]
            m = len(p)
            if u >= m:
                corrupt('Base_Block: face %d: gate edge %d of a face of degree %d' % (f, u, m))
            corners = [p[(u + 1) % m], p[u]]          # the edge p_u -> p_(u+1), reversed
            g = 1 if u == 1 else 0
        last_new = 0
        for j in range(len(corners), n):
            last_new = rd.bit(bm.is_new[0 if j == 0 else 1 + g])
            if last_new:
                if nxt >= V0:
                    corrupt('Base_Block: face %d: a new vertex beyond V_0 = %d' % (f, V0))
                v = nxt
                nxt += 1
            elif j > 0 and rd.bit(bm.in_pred):
                u = rd.uint(bm.pred_index)
                v = ps.open_at(0, corners[j - 1], u) if u < 64 else None
                if v is None:
                    corrupt('Base_Block: face %d corner %d: no open pred entry %d' % (f, j, u))
            elif j == n - 1 and rd.bit(bm.in_succ):
                u = rd.uint(bm.succ_index)
                v = ps.open_at(1, corners[0], u) if u < 64 else None
                if v is None:
                    corrupt('Base_Block: face %d corner %d: no open succ entry %d' % (f, j, u))
            else:
                u = rd.uint(bm.old_index)
                if u >= nxt:
                    corrupt('Base_Block: face %d corner %d: old index %d of %d vertices' % (f, j, u, nxt))
                v = nxt - 1 - u
            corners.append(v)
        c = last_new
        ps.add_face(corners)
        faces.append(corners)
        used += n
    if used != C0 or nxt != V0:
        corrupt('Base_Block: %d corners (C_0 = %d), %d vertices (V_0 = %d)' % (used, C0, nxt, V0))
    return faces


def read_raw_base(p, V0, F0, C0):
    """Raw mode: per face u8 degree, degree x u32 index; then V_0 x 3 x i32."""
    faces = []
    at = 0
    used = 0
    for f in range(F0):
        if at >= len(p):
            corrupt('raw Base_Block: ends inside the faces')
        deg = p[at]
        at += 1
        if deg < 3 or deg > C0 - used or len(p) - at < 4 * deg:
            corrupt('raw Base_Block: face %d of degree %d' % (f, deg))
        faces.append([u32(p, at + 4 * k) for k in range(deg)])
        at += 4 * deg
        used += deg
    if used != C0 or len(p) - at != 12 * V0:
        corrupt('raw Base_Block: degrees sum to %d (C_0 = %d)' % (used, C0))
    coef = [[i32(p, at + 12 * s + 4 * a) for a in range(3)] for s in range(V0)]
    return faces, coef


# ---- the base mesh's checks (FORMAT.md Base_Block, last paragraph; Header: counts vs the hierarchy) -------
class BaseMesh:
    """Half-edge view of the base mesh: what predict(s), the scales and the finest face degrees need."""

    def __init__(self, faces, V0):
        self.faces = faces
        self.V0 = V0
        self.half_edge = {}       # (x, y) -> (face, corner position of x)
        self.edges = 0

    def corner_after(self, v, p):
        """The corner of v whose outgoing half-edge is v -> p, or None."""
        return self.half_edge.get((v, p))


def check_base_mesh(h, faces, limit):
    """Degrees, distinct corners, oriented 2-manifold, every vertex used, closed for Doo-Sabin, and the counts
    of the hierarchy (levels 1..L follow from V, E, F, C of the base: FORMAT.md Hierarchy numbering) against
    the header's. Returns a BaseMesh with the rings (vertex -> corners in ring order) and boundary flags."""
    V0 = h.V[0]
    mesh = BaseMesh(faces, V0)
    if V0 > HIER_MAX_VERTICES:
        raise StreamError('SL_ERR_LIMIT', 'the base has %d vertices' % V0)
    for f, fc in enumerate(faces):
        if not 3 <= len(fc) <= MAX_DEGREE:
            corrupt('base face %d has %d corners' % (f, len(fc)))
        if h.topology == 2 and len(fc) != 3:
            corrupt('base face %d has %d corners; Topology 2 needs triangles' % (f, len(fc)))
        if any(v >= V0 for v in fc):
            corrupt('base face %d: vertex index out of range' % f)
        if len(set(fc)) != len(fc):
            corrupt('base face %d repeats a vertex' % f)
    if sum(len(fc) for fc in faces) > HIER_MAX_CORNERS:
        raise StreamError('SL_ERR_LIMIT', 'the base has 2^30 corners or more')
    # edges: each half-edge at most once (consistent orientation), so at most two faces per edge
    undirected = set()
    for f, fc in enumerate(faces):
        n = len(fc)
        for i in range(n):
            x, y = fc[i], fc[(i + 1) % n]
            if (x, y) in mesh.half_edge:
                corrupt('edge (%d,%d) is used twice in the same direction' % (x, y))
            mesh.half_edge[(x, y)] = (f, i)
            undirected.add((min(x, y), max(x, y)))
    mesh.edges = len(undirected)
    if h.topology == 3:
        for (x, y) in mesh.half_edge:
            if (y, x) not in mesh.half_edge:
                corrupt('edge (%d,%d) is on a boundary; Topology 3 needs a closed mesh' % (x, y))
    # the hierarchy's counts (a hierarchy beyond the limit is SL_ERR_LIMIT)
    V, E, F, C = V0, mesh.edges, len(faces), sum(len(fc) for fc in faces)
    counts = [(V, F, C)]
    for k in range(h.levels):
        if h.topology == 1:       # quad split: old vertices, edge points, face points; a quad per corner
            V, E, F, C = V + E + F, 2 * E + C, C, 4 * C
        elif h.topology == 2:     # triangle split: old vertices, edge points; 4 triangles per triangle
            V, E, F, C = V + E, 2 * E + 3 * F, 4 * F, 4 * C
        else:                     # Doo-Sabin: a vertex per corner; F-, E- and V-faces
            V, E, F, C = C, 2 * C, F + E + V, 2 * C + 4 * E
        if V > limit or V > HIER_MAX_VERTICES or C > HIER_MAX_CORNERS:
            raise StreamError('SL_ERR_LIMIT', 'level %d of the hierarchy would have %d vertices, %d corners'
                              % (k + 1, V, C))
        counts.append((V, F, C))
    # V_k and F_k against the header before anything else (a decoder must not build a hierarchy larger than the
    # header promises); the corner counts once the base is known to be sound
    for k in range(h.levels + 1):
        if counts[k][:2] != (h.V[k], h.F[k]):
            corrupt('level %d: the hierarchy has V, F = %s, the header %s' % (k, counts[k][:2], (h.V[k], h.F[k])))
    # rings: interior v from its first corner in face order, boundary v from its outgoing boundary edge,
    # turning to the face across the edge that enters v (FORMAT.md Hierarchy numbering: Rings)
    first = [None] * V0
    n_corners = [0] * V0
    bstart = [None] * V0
    for f, fc in enumerate(faces):
        for i, v in enumerate(fc):
            if first[v] is None:
                first[v] = (f, i)
            n_corners[v] += 1
            if (fc[(i + 1) % len(fc)], v) not in mesh.half_edge:
                if bstart[v] is not None:
                    corrupt('vertex %d is non-manifold (several boundary fans)' % v)
                bstart[v] = (f, i)
    mesh.ring = []
    mesh.boundary = []
    for v in range(V0):
        if first[v] is None:
            corrupt('vertex %d is not used by any face' % v)
        k0 = bstart[v] if bstart[v] is not None else first[v]
        ring = []
        k = k0
        while True:
            if len(ring) == n_corners[v]:
                corrupt('vertex %d is non-manifold (its faces form several fans)' % v)
            ring.append(k)
            f, i = k
            p = faces[f][i - 1]               # the edge p -> v enters v in face f
            k = mesh.corner_after(v, p)       # v's corner in the face across it (v -> p)
            if k is None or k == k0:
                break
        if len(ring) != n_corners[v]:
            corrupt('vertex %d is non-manifold (its faces form several fans)' % v)
        mesh.ring.append(ring)
        mesh.boundary.append(bstart[v] is not None)
    for k in range(h.levels + 1):
        if counts[k] != (h.V[k], h.F[k], h.C[k]):
            corrupt('level %d: the hierarchy has V, F, C = %s, the header %s'
                    % (k, counts[k], (h.V[k], h.F[k], h.C[k])))
    return mesh


# ---- the base scales sigma_0 (SCHEMES.md 0.5) ------------------------------------------------------------
COS2PI_TABLE = {  # SCHEMES.md 0.3: cos(2 pi / n), n = 3..32, as binary64 bits
    3: 'bfe0000000000000', 4: '0000000000000000', 5: '3fd3c6ef372fe950', 6: '3fe0000000000000',
    7: '3fe3f3a0e28bedd1', 8: '3fe6a09e667f3bcd', 9: '3fe8836fa2cf5039', 10: '3fe9e3779b97f4a8',
    11: '3feaeb8c8764f0ba', 12: '3febb67ae8584caa', 13: '3fec55a7e00740e9', 14: '3fecd4bca9cb5c71',
    15: '3fed3bc3aeff7f95', 16: '3fed906bcf328d46', 17: '3fedd6d000370991', 18: '3fee11f642522d1c',
    19: '3fee442285231be1', 20: '3fee6f0e134454ff', 21: '3fee940d6bb98cc5', 22: '3feeb42a9bcd5057',
    23: '3feed037ea3d2dbb', 24: '3feee8dd4748bf15', 25: '3feefea21d101ee0', 26: '3fef11f493053d00',
    27: '3fef232eff15c9e6', 28: '3fef329c0558e969', 29: '3fef4079c06c0992', 30: '3fef4cfc327a0080',
    31: '3fef584f2ce43b84', 32: '3fef6297cff75cb0'}


def bits_to_double(hexbits):
    return struct.unpack('<d', struct.pack('<Q', int(hexbits, 16)))[0]


def cos2pi(j, n):
    """SCHEMES.md 0.3: deterministic cos(2 pi j / n). Python floats are binary64, every operation rounded."""
    if n == 0:
        return 1.0
    j %= n
    if j == 1 and 3 <= n <= 32:
        return bits_to_double(COS2PI_TABLE[n])
    num = 8 * j
    octant = num // n
    rem = num - octant * n
    f = rem / n                               # int / int: the correctly rounded quotient, as (double)/(double)
    quarter_pi = bits_to_double('3fe921fb54442d18')
    a = quarter_pi * (1.0 - f) if octant & 1 else quarter_pi * f
    x2 = a * a
    t = s_cos = 1.0
    for i in range(1, 12):
        t = (-t * x2) / float((2 * i - 1) * (2 * i))
        s_cos = s_cos + t
    t = s_sin = a
    for i in range(1, 12):
        t = (-t * x2) / float((2 * i) * (2 * i + 1))
        s_sin = s_sin + t
    return (s_cos, s_sin, -s_sin, -s_cos, -s_cos, -s_sin, s_sin, s_cos)[octant]


def ds_face_D(n):
    """SCHEMES.md 6.1: the diagonal D of the LDL^T factor of the Doo-Sabin circulant of degree n."""
    a = [(n + 5.0) / (4.0 * n)] + [(3.0 + 2.0 * cos2pi(j, n)) / (4.0 * n) for j in range(1, n)]
    L = [[0.0] * n for _ in range(n)]
    D = [0.0] * n
    for j in range(n):
        d = a[0]
        for k in range(j):
            d -= L[j][k] * L[j][k] * D[k]
        D[j] = d
        L[j][j] = 1.0
        for i in range(j + 1, n):
            x = a[(i - j) % n]
            for k in range(j):
                x -= L[i][k] * L[j][k] * D[k]
            L[i][j] = x / d
    return D


BSPLINE_B = {1: 1.0, 2: 0.25, 3: 0.0625}


def base_scales(h, mesh):
    """sigma_0 per base vertex, or (None, reason). sigma_L = 1; a step passes sigma_(k+1) down to sigma_k.
    Steps k >= 1 must keep sigma constant (c) over their coarse slots: B-spline (c * b), interp-quad,
    interp-tri (c), interp-dual (the mean of c over a vertex's 4 corners: every vertex of a level >= 1 of a
    Doo-Sabin hierarchy has valence 4, so the mean is exactly c). Step 0 may be any scheme: its sigma_C[v]
    uses sigma_F = c and the base connectivity only."""
    V0, L = h.V[0], h.levels
    if L == 0:
        return [1.0] * V0, 'all 1 (L = 0)'
    c = 1.0
    for k in range(L - 1, 0, -1):
        s = h.schemes[k]
        if s in BSPLINE_B:
            c = c * BSPLINE_B[s]
        elif s in (4, 5, 6):
            return None, ('step %d (%s) is scale-tracked: sigma_%d depends on the refinement hierarchy above '
                          'level %d, which this reader does not build' % (k, SCHEMES[s][0], k, k))
    s0 = h.schemes[0]
    valence = [len(mesh.ring[v]) + (1 if mesh.boundary[v] else 0) for v in range(V0)]   # ring edges n_v
    if s0 in BSPLINE_B:
        return [c * BSPLINE_B[s0]] * V0, 'constant (B-spline and interpolating steps)'
    if s0 in (7, 8):
        return [c] * V0, 'constant (interpolating steps)'
    if s0 == 9:   # interp-dual: (sum of sigma_F over v's corners) / k, summed in vertCorners order
        out = []
        for v in range(V0):
            acc = 0.0
            for _ in mesh.ring[v]:
                acc += c
            out.append(acc / len(mesh.ring[v]))
        return out, 'interp-dual means of a constant'
    if s0 == 4:   # Loop, SCHEMES.md 4.1: sigma_C[v] = beta_v * sigma_F[v]
        out = []
        for v in range(V0):
            n = valence[v]
            if mesh.boundary[v]:
                beta = 0.5
            elif n >= 3:
                t = 0.375 + 0.25 * cos2pi(1, n)
                alpha = 0.375 + t * t
                beta = (8 * alpha - 3) / 5
            else:
                alpha = 1.0
                beta = (8 * alpha - 3) / 5
            out.append(beta * c)
        return out, 'Loop beta_v at step 0'
    if s0 == 5:   # Catmull-Clark, SCHEMES.md 5: sigma_C[v] = c_v * sigma_F[v]
        out = []
        for v in range(V0):
            n = valence[v]
            if mesh.boundary[v]:
                cv = 0.5
            elif n <= 3:
                cv = 0.25
            else:
                cv = (n - 3.0) / n
            out.append(cv * c)
        return out, 'Catmull-Clark c_v at step 0'
    # Doo-Sabin, SCHEMES.md 6.2-6.3: tau of a corner at position i of an n-gon = sigma_F * D_i; v's corners in
    # ring order (vertCorners); the designated one wins by the relative margin K; sigma_C[v] = its tau
    K = 1.0 + 1e-9
    Dn = {}
    out = []
    for v in range(V0):
        taus = []
        for (f, i) in mesh.ring[v]:
            n = len(mesh.faces[f])
            if n not in Dn:
                Dn[n] = ds_face_D(n)
            taus.append(c * Dn[n][i])
        d = 0
        for i in range(1, len(taus)):
            if taus[i] > taus[d] * K:
                d = i
        out.append(taus[d])
    return out, 'Doo-Sabin designated tau at step 0'


# ---- Base_Block: coefficients (FORMAT.md Base_Block, predict(s)) -----------------------------------------
def floor_mean(total, n):
    """mean(x) = floor(sum / n + 1/2), exact."""
    return (2 * total + n) // (2 * n)


def prediction_structure(faces, V0):
    """Per vertex s: its face neighbours below s (once per face shared with s) and its parallelograms
    (a, b, c) with prediction c'(a) + c'(c) - c'(b), walking faces in order, corners in order."""
    third = {}                                    # triangles by half-edge x -> y: their third vertex
    for fc in faces:
        if len(fc) == 3:
            for k in range(3):
                third[(fc[k], fc[(k + 1) % 3])] = fc[(k + 2) % 3]
    nbrs = [[] for _ in range(V0)]
    pars = [[] for _ in range(V0)]
    for fc in faces:
        n = len(fc)
        for k in range(n):
            s, a, c = fc[k], fc[k - 1], fc[(k + 1) % n]
            if a < s:
                nbrs[s].append(a)
            if c < s:
                nbrs[s].append(c)
            if n == 4:
                b = fc[(k + 2) % 4]
            elif n == 3:
                b = third.get((a, c))                 # the triangle across edge (a, c) holds a -> c
            else:
                b = None
            if b is not None and a < s and c < s and b < s:
                pars[s].append((a, b, c))
    return nbrs, pars


def decode_base_coefs(rd, bm, faces, V0, sigma):
    nbrs, pars = prediction_structure(faces, V0)
    coef = []
    q_cache = {}

    def rescaled(s, u, a):
        """c'(u): coef[u] on s's scale."""
        if sigma[s] == sigma[u]:
            return coef[u][a]
        key = (sigma[s], sigma[u])
        q = q_cache.get(key)
        if q is None:
            r = sigma[s] / sigma[u]
            if not r >= 2.0 ** -6:
                r = 2.0 ** -6
            elif r > 2.0 ** 6:
                r = 2.0 ** 6
            q = q_cache[key] = math.floor(r * 16777216.0 + 0.5)
        return (2 * q * coef[u][a] + (1 << 24)) // (1 << 25)

    for s in range(V0):
        P = []
        for a in range(3):
            if pars[s]:
                par = floor_mean(sum(rescaled(s, x, a) + rescaled(s, z, a) - rescaled(s, y, a)
                                     for (x, y, z) in pars[s]), len(pars[s]))
                N = floor_mean(sum(rescaled(s, u, a) for u in nbrs[s]), len(nbrs[s]))
                p = floor_mean(3 * par + N, 4)
            elif nbrs[s]:
                p = floor_mean(sum(rescaled(s, u, a) for u in nbrs[s]), len(nbrs[s]))
            elif s > 0:
                p = rescaled(s, s - 1, a)
            else:
                p = 0
            P.append(max(-MAX_COEF, min(MAX_COEF, p)))
        row = []
        for a in range(3):
            x = P[a] + rd.sint(bm.coord[a])
            if not -MAX_COEF <= x <= MAX_COEF:
                corrupt('Base_Block: coefficient %d axis %d = %d outside +-2^30' % (s, a, x))
            row.append(x)
        coef.append(row)
    return coef


# ---- Order_Block (FORMAT.md Order_Block) -----------------------------------------------------------------
def finest_face_degrees(h, mesh):
    """Degrees of the faces of level L in hierarchy order (FORMAT.md Hierarchy numbering): quad and triangle
    splits make quads and triangles; Doo-Sabin: F-faces (the coarse faces' degrees), E-faces (4), V-faces
    (the coarse vertices' valences, in order of first appearance). Every vertex of a Doo-Sabin level >= 1
    has valence 4."""
    L = h.levels
    if L == 0:
        return [len(fc) for fc in mesh.faces]
    if h.topology == 1:
        return [4] * h.F[L]
    if h.topology == 2:
        return [3] * h.F[L]
    first_seen = []
    seen = set()
    for fc in mesh.faces:
        for v in fc:
            if v not in seen:
                seen.add(v)
                first_seen.append(v)
    deg = [len(fc) for fc in mesh.faces] + [4] * mesh.edges + [len(mesh.ring[v]) for v in first_seen]
    for k in range(1, L):
        deg = deg + [4] * (h.C[k] // 2) + [4] * h.V[k]      # closed: E_k = C_k / 2
    return deg


def decode_order(blk, h, degrees):
    V, F = h.V[h.levels], h.F[h.levels]
    p = blk.payload
    if blk.mode == 1:
        if len(p) != 4 * V + 5 * F:
            corrupt('raw Order_Block: %d bytes, want 4 V_L + 5 F_L = %d' % (len(p), 4 * V + 5 * F))
    else:
        rd = RangeDecoder(p)
        mv, mf, mr = IntModel(), IntModel(), IntModel()
    slot = []
    seen = bytearray(V)
    prev = -1
    for i in range(V):
        s = u32(p, 4 * i) if blk.mode == 1 else prev + 1 + rd.sint(mv)
        if not 0 <= s < V or seen[s]:
            corrupt('Order_Block: slot(%d) = %d is not a permutation entry' % (i, s))
        seen[s] = 1
        slot.append(s)
        prev = s
    face, rot = [], []
    seen = bytearray(F)
    prev = -1
    for j in range(F):
        if blk.mode == 1:
            f, r = u32(p, 4 * V + 5 * j), p[4 * V + 5 * j + 4]
        else:
            f = prev + 1 + rd.sint(mf)
            r = rd.uint(mr)
        if not 0 <= f < F or seen[f]:
            corrupt('Order_Block: face(%d) = %d is not a permutation entry' % (j, f))
        seen[f] = 1
        prev = f
        if r >= degrees[f]:
            corrupt('Order_Block: rotation(%d) = %d, face %d has degree %d' % (j, r, f, degrees[f]))
        face.append(f)
        rot.append(r)
    if blk.mode == 0:
        rd.finish('Order_Block')
    return slot, face, rot


# ---- the frame -------------------------------------------------------------------------------------------
def write_block(mode, payload):
    out = bytearray()
    n = len(payload)
    while n >= 0x80:
        out.append((n & 0x7F) | 0x80)
        n >>= 7
    out.append(n)
    body = bytes([mode]) + bytes(payload)
    return bytes(out) + body + struct.pack('<I', crc32(body))


def read_stream(b, out, max_vertices=1 << 26, raw_copy=None, relabel=False):
    def say(line):
        out.write(line + '\n')

    h = parse_header(b, max_vertices)
    names = ' '.join(SCHEMES[s][0] for s in h.schemes) or '-'
    say('# header: %d bytes, version %d, flags 0x%02x, topology %s, %d levels, schemes %s'
        % (h.size, VERSION, h.flags, TOPOLOGIES[h.topology], h.levels, names))
    for k in range(h.levels + 1):
        say('# level %d: V %d, F %d, C %d' % (k, h.V[k], h.F[k], h.C[k]))
    if h.has_quant:
        say('# quantization: origin %r %r %r, step %r' % (h.origin + (h.step,)))
    bound = frame_bound(h)
    if len(b) > bound:
        raise StreamError('SL_ERR_TRAILING', 'the input (%d bytes) is longer than the frame bound %d'
                          % (len(b), bound))
    V0, F0, C0 = h.V[0], h.F[0], h.C[0]

    # Base_Block
    blk = take_block(b, h.size, bound, 'Base_Block')
    p = blk.payload
    say('# Base_Block: %s, %d payload bytes' % (('coded', 'raw')[blk.mode], len(p)))
    coef = None
    if blk.mode == 1:
        if len(p) != F0 + 4 * C0 + 12 * V0:
            corrupt('raw Base_Block: %d bytes, want F_0 + 4 C_0 + 12 V_0 = %d' % (len(p), F0 + 4 * C0 + 12 * V0))
        faces, coef = read_raw_base(p, V0, F0, C0)
        mesh = check_base_mesh(h, faces, min(max_vertices, 0xFFFFFFFF))
        for s in range(V0):
            for a in range(3):
                if not -MAX_COEF <= coef[s][a] <= MAX_COEF:
                    corrupt('raw Base_Block: coefficient %d axis %d outside +-2^30' % (s, a))
        sigma, how = base_scales(h, mesh)
    else:
        if F0 + C0 + 3 * V0 > (len(p) + 1) << 19:
            corrupt('coded Base_Block: %d decisions cannot fit in %d bytes' % (F0 + C0 + 3 * V0, len(p)))
        rd = RangeDecoder(p)
        bm = BaseModels()
        faces = decode_connectivity(rd, bm, V0, F0, C0)
        mesh = check_base_mesh(h, faces, min(max_vertices, 0xFFFFFFFF))
        sigma, how = base_scales(h, mesh)
        if sigma is not None:
            coef = decode_base_coefs(rd, bm, faces, V0, sigma)
            rd.finish('Base_Block')
    say('# note: the plan checks of SCHEMES.md (is the Scheme list buildable over the hierarchy) are not made')
    say('base %d %d' % (V0, F0))
    for fc in faces:
        say('face ' + ' '.join(map(str, fc)))
    if coef is not None and sigma is not None:
        say('# sigma_0: %s' % how)
        for s in range(V0):
            say('coef ' + ' '.join('%.17g' % (coef[s][a] / sigma[s]) for a in range(3)))
    elif blk.mode == 0:
        say('# coefficients: not decoded: sigma_0 not derivable: %s' % how)
    else:
        say('# coefficients: read (raw) but not printed: sigma_0 not derivable: %s' % how)

    # Level_Block[1..L]: framing, mode, sizes, predictor byte; residuals out of scope
    at = blk.end
    new_blocks = [b[:h.size]]
    if raw_copy is not None and coef is not None and sigma is not None:
        label = list(range(V0))
        if relabel:
            label = [V0 - 1 - v for v in range(V0)]      # base vertex v is stored as label[v]
        raw = bytearray()
        for fc in faces:
            raw.append(len(fc))
            raw += b''.join(struct.pack('<I', label[v]) for v in fc)
        inv = [0] * V0
        for v in range(V0):
            inv[label[v]] = v
        for s in range(V0):
            raw += struct.pack('<3i', *coef[inv[s]])
        new_blocks.append(write_block(1, raw))
    else:
        new_blocks.append(b[blk.start:blk.end])
    for j in range(1, h.levels + 1):
        blk = take_block(b, at, bound, 'Level_Block[%d]' % j)
        p = blk.payload
        nd = h.V[j] - h.V[j - 1]
        if blk.mode == 1:
            if len(p) != 12 * nd:
                corrupt('raw Level_Block[%d]: %d bytes, want 12 (V_j - V_(j-1)) = %d' % (j, len(p), 12 * nd))
            for i in range(3 * nd):
                if not -MAX_COEF <= i32(p, 4 * i) <= MAX_COEF:
                    corrupt('raw Level_Block[%d]: detail coefficient outside +-2^30' % j)
            say('# Level_Block[%d]: raw, %d details' % (j, nd))
        else:
            if len(p) < 1:
                corrupt('coded Level_Block[%d]: empty payload' % j)
            q0, q1 = p[0] & 15, p[0] >> 4
            if q0 > 8 or q1 > 8:
                corrupt('coded Level_Block[%d]: predictor byte 0x%02x' % (j, p[0]))
            rd = RangeDecoder(p[1:])
            shear = rd.bypass(1)
            if shear:
                shear += rd.bypass(1)  # the frame's form: 1 of the residuals, 2 of the details
            say('# Level_Block[%d]: coded, %d payload bytes, q0 %d, q1 %d, shear %d (residuals not decoded)'
                % (j, len(p), q0, q1, shear))
        new_blocks.append(b[blk.start:blk.end])
        at = blk.end

    order = None
    if h.has_order:
        blk = take_block(b, at, bound, 'Order_Block')
        order = decode_order(blk, h, finest_face_degrees(h, mesh))
        say('# Order_Block: %s, %d payload bytes' % (('coded', 'raw')[blk.mode], len(blk.payload)))
        at = blk.end
    if at != len(b):
        raise StreamError('SL_ERR_TRAILING', '%d bytes after the frame' % (len(b) - at))
    if order is not None:                 # printed once the frame is known to be complete
        slot, face, rot = order
        say('order %d %d' % (len(slot), len(face)))
        for i, s in enumerate(slot):
            say('vslot %d %d' % (i, s))
        for j in range(len(face)):
            say('fslot %d %d %d' % (j, face[j], rot[j]))
        if raw_copy is not None:
            raw = b''.join(struct.pack('<I', s) for s in slot) + \
                b''.join(struct.pack('<IB', face[j], rot[j]) for j in range(len(face)))
            new_blocks.append(write_block(1, raw))
    if raw_copy is not None:
        with open(raw_copy, 'wb') as f:
            f.write(b''.join(new_blocks))
    say('end ok')


def main(argv):
    max_vertices = 1 << 26
    raw_copy = None
    relabel = False
    args = argv[1:]
    path = None
    while args:
        a = args.pop(0)
        if a == '--max-vertices' and args:
            max_vertices = int(args.pop(0))
        elif a == '--raw-copy' and args:
            raw_copy = args.pop(0)
        elif a == '--relabel':
            relabel = True
        elif a in ('-h', '--help'):
            sys.stdout.write(__doc__)
            return 0
        elif path is None and not a.startswith('--'):
            path = a
        else:
            sys.stderr.write('usage: slift_spec.py [--max-vertices N] [--raw-copy OUT [--relabel]] STREAM\n')
            return 2
    if path is None:
        sys.stderr.write('usage: slift_spec.py [--max-vertices N] [--raw-copy OUT [--relabel]] STREAM\n')
        return 2
    with open(path, 'rb') as f:
        data = f.read()
    return run(data, sys.stdout, max_vertices, raw_copy, relabel)


def run(data, out, max_vertices=1 << 26, raw_copy=None, relabel=False):
    """Reads one stream, writing the line format to out: 0 if it is valid (as far as this reader checks), 1 at
    the first error (an 'error' line)."""
    try:
        read_stream(data, out, max_vertices, raw_copy, relabel)
    except StreamError as e:
        out.write('error %s\n# reason: %s\n' % (e.name, e.why))
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
