#!/usr/bin/env python3
"""make_cases.py -- test streams for tests/sh_spec.sh, made from valid streams, each read by slift_spec.py (in this
process, to save interpreter start-ups) and by the C decoder (tests/spec_dump.c) and compared: damaged copies (each
with the error docs/FORMAT.md names for it), header edits with recomputed CRCs, copies with the Base_Block and
Order_Block stored raw. Per case:
  expect  ok, an SL_ERR_ name (what FORMAT.md says a decoder reports), or - (only: the same as the C decoder)
  mode    full: every data line must equal the C decoder's; base: only the base mesh lines and the error, if
          slift_spec.py finds one (the C decoder may fail later, in a level block, whose residuals slift_spec.py
          does not decode)
Prints one line per failed case (its files are kept in DIR) and "make_cases: N passed, M failed".

usage: make_cases.py --dump SPEC_DUMP DIR STREAM... [--named ERRSTREAM...]
         (every header byte flipped in the first STREAM only; an ERRSTREAM is checked as it is, its file
          name starting with the error FORMAT.md names for it: CORRUPT-..., TRUNCATED-..., as tests/golden-errors)
       make_cases.py --shuffle IN.ply OUT.ply SEED   (binary PLY as `sublift remesh` writes it: int x y z,
                                                       faces as uchar/int lists; permutes vertices and faces and
                                                       rotates faces, for a non-trivial Order_Block)
"""
import io
import os
import random
import struct
import subprocess
import sys

sys.dont_write_bytecode = True                         # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import slift_spec as S  # noqa: E402


def varint(x):
    out = bytearray()
    while x >= 0x80:
        out.append((x & 0x7F) | 0x80)
        x >>= 7
    out.append(x)
    return bytes(out)


class Frame:
    """A stream cut into its header fields and blocks."""

    def __init__(self, b):
        self.b = b
        h = self.h = S.parse_header(b, 1 << 26)
        self.version, self.flags, self.topology, self.levels = S.VERSION, h.flags, h.topology, h.levels
        self.schemes = list(h.schemes)
        self.counts = []
        for k in range(h.levels + 1):
            self.counts += [h.V[k], h.F[k], h.C[k]]
        self.quant = b[h.size - 36:h.size - 4] if h.has_quant else b''
        bound = S.frame_bound(h)
        self.blocks = []
        at = h.size
        while at < len(b):
            blk = S.take_block(b, at, bound, 'block')
            self.blocks.append(blk)
            at = blk.end

    def header(self, counts_raw=None, fix_crc=True, **kw):
        f = dict(version=self.version, flags=self.flags, topology=self.topology, levels=self.levels,
                 schemes=self.schemes, counts=self.counts, quant=self.quant)
        f.update(kw)
        out = bytearray(b'SLFT')
        out += bytes([f['version'], f['flags'], f['topology'], f['levels']]) + bytes(f['schemes'])
        out += counts_raw if counts_raw is not None else b''.join(varint(x) for x in f['counts'])
        out += f['quant']
        crc = S.crc32(bytes(out)) if fix_crc else 0
        return bytes(out) + struct.pack('<I', crc)

    def body(self):
        return self.b[self.h.size:]

    def block_bytes(self, i):
        blk = self.blocks[i]
        return self.b[blk.start:blk.end]

    def with_block(self, i, data):
        blk = self.blocks[i]
        return self.b[:blk.start] + data + self.b[blk.end:]


def reblock(mode, payload):
    return S.write_block(mode, payload)


def data_lines(text):
    return [line for line in text.split('\n') if line and not line.startswith('#')]


class Cases:
    passed = 0
    failed = 0

    def __init__(self, dump, outdir, prefix):
        self.dump, self.outdir, self.prefix = dump, outdir, prefix
        self.tmp = os.path.join(outdir, 'case.slft')

    def add(self, name, data, expect, mode='full', max_vertices=1 << 26):
        name = '%s-%s' % (self.prefix, name)
        out = io.StringIO()
        S.run(bytes(data), out, max_vertices)
        with open(self.tmp, 'wb') as f:
            f.write(data)
        c = subprocess.run([self.dump, '--max-vertices', str(max_vertices), self.tmp], stdout=subprocess.PIPE,
                           universal_newlines=True).stdout
        py, cl = data_lines(out.getvalue()), data_lines(c)
        if not any(x.startswith('coef ') for x in py):          # base coefficients not decoded here
            cl = [x for x in cl if not x.startswith('coef ')]
        err = [x for x in py if x.startswith('error ')]
        got = err[0].split()[1] if err else 'ok'
        why = []
        if mode == 'full' and py != cl:
            why.append('output differs from the C decoder')
        if mode == 'base':
            keep = ('base ', 'face ', 'coef ')
            if [x for x in py if x.startswith(keep)] != [x for x in cl if x.startswith(keep)]:
                why.append('base mesh differs from the C decoder')
            if err and err != [x for x in cl if x.startswith('error ')]:
                why.append('error differs from the C decoder')
        if expect != '-' and got != expect:
            why.append('reports %s, FORMAT.md names %s' % (got, expect))
        if not why:
            Cases.passed += 1
            return
        Cases.failed += 1
        path = os.path.join(self.outdir, name)
        with open(path + '.slft', 'wb') as f:
            f.write(data)
        with open(path + '.py.txt', 'w') as f:
            f.write(out.getvalue())
        with open(path + '.c.txt', 'w') as f:
            f.write(c)
        sys.stdout.write('make_cases: CHECK failed: %s: %s (kept as %s.*)\n' % (name, '; '.join(why), path))


def flipped(b, at, mask):
    b = bytearray(b)
    b[at] ^= mask
    return bytes(b)


def decodes_coefs(b):
    """slift_spec.py decodes this stream's base coefficients (sigma_0 derivable, no error before)."""
    out = io.StringIO()
    S.run(b, out)
    return '\ncoef ' in out.getvalue()


def make(dump, src, outdir, prefix, sweep=True):
    b = open(src, 'rb').read()
    full_base = decodes_coefs(b)
    fr = Frame(b)
    h = fr.h
    L = h.levels
    cs = Cases(dump, outdir, prefix)
    body = fr.body()

    # header bytes flipped (all of them with sweep, else a few): magic and Version -> SL_ERR_VERSION, anything
    # else -> SL_ERR_CORRUPT (a check before the CRC, or the CRC)
    for at in range(h.size) if sweep else sorted({0, 3, 4, 5, 6, 7, 8, 9, h.size - 5, h.size - 1}):
        cs.add('hflip%d' % at, flipped(b, at, 0x01), 'SL_ERR_VERSION' if at < 5 else 'SL_ERR_CORRUPT')
        cs.add('hflip%dx80' % at, flipped(b, at, 0x80), 'SL_ERR_VERSION' if at < 5 else '-')

    # header fields edited, CRC recomputed
    cs.add('version2', fr.header(version=2) + body, 'SL_ERR_VERSION')
    cs.add('flags4', fr.header(flags=fr.flags | 4) + body, 'SL_ERR_CORRUPT')
    cs.add('flags80', fr.header(flags=fr.flags | 0x80) + body, 'SL_ERR_CORRUPT')
    if h.has_quant:    # no quantization: a valid stream
        cs.add('noquant', fr.header(flags=fr.flags & ~1, quant=b'') + body, 'ok')
        nan, inf = float('nan'), float('inf')
        for name, q in (('step0', (0.0, 0.0, 0.0, 0.0)), ('stepneg', (0.0, 0.0, 0.0, -1.0)),
                        ('stepnan', (0.0, 0.0, 0.0, nan)), ('origininf', (inf, 0.0, 0.0, 1.0)),
                        ('originnan', (0.0, nan, 0.0, 1.0)), ('quantok', (-1.5, 2.25, 1e300, 1e-300))):
            cs.add(name, fr.header(quant=struct.pack('<4d', *q)) + body, 'ok' if name == 'quantok' else 'SL_ERR_CORRUPT')
    if h.has_order:    # the Order_Block becomes trailing bytes (beyond the frame bound or after the frame)
        cs.add('noorder', fr.header(flags=fr.flags & ~2) + body, 'SL_ERR_TRAILING')
    else:              # an Order_Block is announced but missing
        cs.add('order', fr.header(flags=fr.flags | 2) + body, 'SL_ERR_TRUNCATED')
    for t in (0, 4, 255):
        cs.add('topo%d' % t, fr.header(topology=t) + body, 'SL_ERR_CORRUPT')
    other = 2 if fr.topology != 2 else 1
    cs.add('topo-other', fr.header(topology=other) + body, 'SL_ERR_CORRUPT')     # schemes of another topology
    cs.add('levels13', fr.header(levels=13, schemes=fr.schemes + [fr.schemes[-1]] * (13 - L),
                                  counts=fr.counts + fr.counts[-3:] * (13 - L)) + body, 'SL_ERR_CORRUPT')
    if L:
        for name, s in (('scheme0', 0), ('scheme10', 10), ('scheme255', 255)):
            cs.add(name, fr.header(schemes=[s] + fr.schemes[1:]) + body, 'SL_ERR_CORRUPT')
        wrong = {1: 4, 2: 5, 3: 7}[fr.topology]
        cs.add('scheme-topo', fr.header(schemes=fr.schemes[:-1] + [wrong]) + body, 'SL_ERR_CORRUPT')
        # other valid schemes: sigma_0 changes with them, so the base coefficients do; the level blocks then
        # no longer fit (the C decoder may fail there), so only the base mesh is compared, and only where
        # slift_spec.py derives sigma_0 (else it could not see an error in the base coefficients)
        same_topo = [s for s in sorted(S.SCHEMES) if S.SCHEMES[s][1] == fr.topology]
        for i in range(len(same_topo)):
            for j in range(len(same_topo)):
                sch = [same_topo[j]] + [same_topo[(i + k) % len(same_topo)] for k in range(1, L)]
                data = fr.header(schemes=sch) + body
                if sch != fr.schemes and decodes_coefs(data):
                    cs.add('schemes-%s' % '-'.join(map(str, sch)), data, '-', 'base')
    # counts
    V0, F0, C0 = h.V[0], h.F[0], h.C[0]

    def counts(**kw):
        c = list(fr.counts)
        for key, val in kw.items():
            what, k = key[0], int(key[1:]) if key[1:] != 'L' else L
            c[3 * k + 'VFC'.index(what)] = val
        return c
    lim = 1 << 26
    for name, c, want in (('V0zero', counts(V0=0), 'SL_ERR_CORRUPT'), ('F0zero', counts(F0=0), 'SL_ERR_CORRUPT'),
                          ('C0low', counts(C0=3 * F0 - 1), 'SL_ERR_CORRUPT'),
                          ('C0high', counts(C0=64 * F0 + 1), 'SL_ERR_CORRUPT'),
                          ('VLlimit', counts(VL=lim + 1), 'SL_ERR_LIMIT'),
                          ('FLlimit', counts(FL=4 * lim + 1, CL=12 * lim + 12), 'SL_ERR_LIMIT'),
                          ('CLlimit', counts(CL=8 * lim + 65), 'SL_ERR_LIMIT'),
                          ('VLatlimit', counts(VL=lim), 'SL_ERR_CORRUPT'),       # within the limit: the hierarchy
                          ('V0limit', counts(V0=lim + 1), 'SL_ERR_LIMIT'),
                          ('V0zero-VLlimit', counts(V0=0, VL=lim + 1), 'SL_ERR_CORRUPT'),   # k = 0 first
                          ('V0more', counts(V0=V0 + 1), 'SL_ERR_CORRUPT'),
                          ('F0more', counts(F0=F0 + 1), 'SL_ERR_CORRUPT'),
                          ('FLmore', counts(FL=h.F[L] + 1), 'SL_ERR_CORRUPT'),
                          ('CLmore', counts(CL=h.C[L] + 1), 'SL_ERR_CORRUPT')):
        cs.add(name, fr.header(counts=c) + body, want)
    if L:
        cs.add('V1low', fr.header(counts=counts(V1=V0)) + body, 'SL_ERR_CORRUPT')
    # the decoder's vertex limit: the header's counts, then the hierarchy's (a header that understates V_L)
    VL = h.V[L]
    cs.add('limit-at', b, 'ok', max_vertices=VL)
    cs.add('limit-below', b, 'SL_ERR_LIMIT', max_vertices=VL - 1)
    if L:
        m = h.V[L - 1] + 1
        F = 8 * m // 3 - 1  # C = 3 F within 8 V_L (FORMAT.md count rules) and the limit
        low = fr.header(counts=counts(VL=m, FL=F, CL=3 * F)) + body
        if len(low) <= S.frame_bound(S.parse_header(low, 1 << 26)):
            cs.add('hier-limit', low, 'SL_ERR_LIMIT', max_vertices=m)
            cs.add('hier-counts', low, 'SL_ERR_CORRUPT')
    # 12 levels claimed with small counts: the hierarchy of the base passes the limit (2^26), or, with the
    # largest limit, 2^28 vertices or 2^30 - 1 corners. Only where slift_spec.py finds SL_ERR_LIMIT: the C decoder
    # builds a hierarchy within the limits before it compares its counts with the header's (gigabytes here)
    c12 = fr.counts[:3]
    for k in range(1, 13):
        c12 += [V0 + k if k < 12 else 1 << 20, F0, C0]
    s12 = fr.schemes[0] if fr.schemes else {1: 7, 2: 8, 3: 9}[fr.topology]
    hdr12 = fr.header(levels=12, schemes=[s12] * 12, counts=c12)
    for name, maxv in (('levels12-limit', 1 << 26), ('levels12-hier28', (1 << 32) - 1)):
        out = io.StringIO()
        S.run(hdr12 + body, out, maxv)
        if '\nerror SL_ERR_LIMIT\n' in out.getvalue():
            cs.add(name, hdr12 + body, 'SL_ERR_LIMIT', max_vertices=maxv)
    raw = b''.join(varint(x) for x in fr.counts)
    first = varint(fr.counts[0])
    cs.add('varint-long', fr.header(counts_raw=bytes([first[0] | 0x80, 0]) + raw[len(first):]) + body,
           'SL_ERR_CORRUPT')                                          # not of minimal length
    cs.add('varint-33bit', fr.header(counts_raw=b'\xff\xff\xff\xff\x1f' + raw[len(first):]) + body,
           'SL_ERR_CORRUPT')

    # truncation: inside the header, at and inside every block
    cuts = {0, 2, 3, 5, 7, 8, 9, h.size - 5, h.size - 1, h.size, h.size + 1, len(b) - 1}
    for blk in fr.blocks:
        cuts |= {blk.start + 1, blk.start + 2, (blk.start + blk.end) // 2, blk.end - 4, blk.end - 1, blk.end}
    for n in sorted(c for c in cuts if 0 <= c < len(b)):
        cs.add('cut%d' % n, b[:n], 'SL_ERR_TRUNCATED')
    cs.add('not-magic', b'SX', 'SL_ERR_VERSION')
    cs.add('magic-prefix', b'SL', 'SL_ERR_TRUNCATED')
    # trailing bytes: after the frame, and beyond the frame bound (rejected as soon as the header is read)
    cs.add('trail1', b + b'\0', 'SL_ERR_TRAILING')
    cs.add('trail-bound', b + bytes(S.frame_bound(h) - len(b) + 1), 'SL_ERR_TRAILING')
    cs.add('trail-frame', b + b, 'SL_ERR_TRAILING')

    # blocks: bad CRC (payload byte, CRC byte, Mode byte), Mode 2, Mode raw on a coded payload, Size too large
    for i, blk in enumerate(fr.blocks):
        p0 = blk.end - 4 - len(blk.payload)            # first payload byte
        if blk.payload:
            cs.add('b%d-payload' % i, flipped(b, p0 + len(blk.payload) // 2, 0x10), 'SL_ERR_CORRUPT')
        cs.add('b%d-crc' % i, flipped(b, blk.end - 2, 0x01), 'SL_ERR_CORRUPT')
        cs.add('b%d-modeflip' % i, flipped(b, p0 - 1, 0x01), 'SL_ERR_CORRUPT')
        cs.add('b%d-mode2' % i, fr.with_block(i, reblock(2, blk.payload)), 'SL_ERR_CORRUPT')
        if blk.mode == 0:
            cs.add('b%d-asraw' % i, fr.with_block(i, reblock(1, blk.payload)), 'SL_ERR_CORRUPT')
        big = varint(S.frame_bound(h) + 1) + fr.block_bytes(i)[len(varint(len(blk.payload))):]
        cs.add('b%d-size' % i, fr.with_block(i, big), 'SL_ERR_CORRUPT')
        cs.add('b%d-size32' % i, fr.with_block(i, b'\xff\xff\xff\xff\x0f' + big[len(varint(S.frame_bound(h) + 1)):]),
               'SL_ERR_CORRUPT')
        # predictor nibbles of coded level blocks
        if 1 <= i <= L and blk.mode == 0:
            for name, pb in (('q0', (blk.payload[0] & 0xF0) | 9), ('q1', (blk.payload[0] & 0x0F) | 0x90),
                             ('qF', 0xFF)):
                cs.add('b%d-%s' % (i, name), fr.with_block(i, reblock(0, bytes([pb]) + blk.payload[1:])),
                       'SL_ERR_CORRUPT')
            cs.add('b%d-empty' % i, fr.with_block(i, reblock(0, b'')), 'SL_ERR_CORRUPT')
    # a coded Base_Block's range-coder stream must be consumed exactly
    base = fr.blocks[0]
    if base.mode == 0 and full_base:
        cs.add('base-longer', fr.with_block(0, reblock(0, base.payload + b'\0')), '-', 'full')
        cs.add('base-shorter', fr.with_block(0, reblock(0, base.payload[:-1])), '-', 'full')

    # raw copies: the Base_Block (when its coefficients were decoded) and the Order_Block stored raw
    rawpath = os.path.join(outdir, 'rawcopy.tmp')
    if S.run(b, io.StringIO(), raw_copy=rawpath) == 0 and os.path.exists(rawpath):
        rb = open(rawpath, 'rb').read()
        os.remove(rawpath)
        if rb != b:
            cs.add('raw', rb, 'ok')
            S.run(b, io.StringIO(), raw_copy=rawpath, relabel=True)
            rl = open(rawpath, 'rb').read()
            os.remove(rawpath)
            if rl != rb:
                cs.add('raw-relabel', rl, 'ok')
            rf = Frame(rb)
            rbase = rf.blocks[0]
            if rbase.mode == 1:
                make_raw_base_cases(cs, rf, rbase)
            if h.has_order and rf.blocks[-1].mode == 1:
                make_raw_order_cases(cs, rf, rf.blocks[-1])


def make_raw_base_cases(cs, fr, blk):
    h = fr.h
    p = bytearray(blk.payload)
    V0, F0, C0 = h.V[0], h.F[0], h.C[0]
    coef0 = len(p) - 12 * V0

    def case(name, q, want='SL_ERR_CORRUPT', mode='full'):
        cs.add(name, fr.with_block(0, reblock(1, bytes(q))), want, mode)
    q = bytearray(p)
    q[coef0:coef0 + 4] = struct.pack('<i', (1 << 30) + 1)
    case('rawbase-coef', q)
    q = bytearray(p)
    q[coef0 + 8:coef0 + 12] = struct.pack('<i', -(1 << 30))
    case('rawbase-coefmin', q, '-', 'base')
    case('rawbase-long', p + b'\0')
    case('rawbase-short', p[:-1])
    q = bytearray(p)
    q[0] = 2
    case('rawbase-deg2', q)
    d = p[0]
    q = bytearray(p)
    q[5:9] = q[1:5]                                    # face 0 repeats its first corner
    case('rawbase-repeat', q)
    q = bytearray(p)
    q[1:5] = struct.pack('<I', V0)                     # an index out of range
    case('rawbase-index', q)
    q = bytearray(p)                                   # face 0 reversed: inconsistent orientation
    idx = [q[1 + 4 * k:5 + 4 * k] for k in range(d)]
    q[1:1 + 4 * d] = b''.join(reversed(idx))
    case('rawbase-flip', q)
    q = bytearray(p)                                   # face 0 rotated: the same mesh, other corner order
    q[1:1 + 4 * d] = b''.join(idx[1:] + idx[:1])
    case('rawbase-rotate', q, '-', 'base')


def make_raw_order_cases(cs, fr, blk):
    h = fr.h
    L = h.levels
    V, F = h.V[L], h.F[L]
    p = bytearray(blk.payload)
    i = len(fr.blocks) - 1

    def case(name, q, want='SL_ERR_CORRUPT'):
        cs.add(name, fr.with_block(i, reblock(1, bytes(q))), want)
    q = bytearray(p)
    q[0:4] = q[4:8]                                    # slot(0) = slot(1)
    case('raworder-dupslot', q)
    q = bytearray(p)
    q[0:4] = struct.pack('<I', V)
    case('raworder-slotrange', q)
    q = bytearray(p)
    q[4 * V:4 * V + 4] = q[4 * V + 5:4 * V + 9]        # face(0) = face(1)
    case('raworder-dupface', q)
    q = bytearray(p)
    q[4 * V + 4] = 64                                  # rotation(0) = 64 >= any degree
    case('raworder-rot64', q)
    q = bytearray(p)
    q[4 * V + 4] = (q[4 * V + 4] + 1) % 3              # another valid rotation (faces have >= 3 corners)
    case('raworder-rot', q, 'ok')
    case('raworder-long', p + b'\0')


def shuffle_ply(src, dst, seed):
    b = open(src, 'rb').read()
    end = b.index(b'end_header\n') + len(b'end_header\n')
    head = b[:end].decode('ascii').split('\n')
    nv = nf = 0
    for line in head:
        t = line.split()
        if t[:2] == ['element', 'vertex']:
            nv = int(t[2])
        if t[:2] == ['element', 'face']:
            nf = int(t[2])
    verts = [struct.unpack_from('<3i', b, end + 12 * i) for i in range(nv)]
    at = end + 12 * nv
    faces = []
    for _ in range(nf):
        d = b[at]
        faces.append(list(struct.unpack_from('<%di' % d, b, at + 1)))
        at += 1 + 4 * d
    rng = random.Random(seed)
    perm = list(range(nv))
    rng.shuffle(perm)                                  # new vertex i is old vertex perm[i]
    new_of = [0] * nv
    for i, o in enumerate(perm):
        new_of[o] = i
    rng.shuffle(faces)
    out = bytearray(b[:end])
    for o in perm:
        out += struct.pack('<3i', *verts[o])
    for f in faces:
        r = rng.randrange(len(f))
        f = f[r:] + f[:r]
        out += bytes([len(f)]) + struct.pack('<%di' % len(f), *[new_of[v] for v in f])
    open(dst, 'wb').write(out)


if __name__ == '__main__':
    if len(sys.argv) == 5 and sys.argv[1] == '--shuffle':
        shuffle_ply(sys.argv[2], sys.argv[3], int(sys.argv[4]))
    elif len(sys.argv) >= 5 and sys.argv[1] == '--dump':
        args = sys.argv[4:]
        named = args[args.index('--named') + 1:] if '--named' in args else []
        args = args[:len(args) - len(named) - (1 if named else 0)]
        for i, src in enumerate(args):           # every header byte flipped in the first stream only
            make(sys.argv[2], src, sys.argv[3], os.path.splitext(os.path.basename(src))[0], i == 0)
        cs = Cases(sys.argv[2], sys.argv[3], 'named')
        for src in named:                        # NAME-...: the stream as is, expecting SL_ERR_NAME
            name = os.path.splitext(os.path.basename(src))[0]
            cs.add(name, open(src, 'rb').read(), 'SL_ERR_' + name.split('-')[0])
        sys.stdout.write('make_cases: %d passed, %d failed\n' % (Cases.passed, Cases.failed))
        sys.exit(1 if Cases.failed else 0)
    else:
        sys.stderr.write(__doc__)
        sys.exit(2)
