#!/usr/bin/env python3
"""report.py -- turn bench/run.sh's raw measurements into bench.md, bench.csv and bench.svg.

usage: report.py RUN_DIR OUT_DIR
RUN_DIR holds meta.csv (per mesh: sizes of the raw PLY, gzip -9, xz -9, draco_encoder -cl 10),
rows.csv (per codec/scheme/level, from bx_draco and b_codec), env.txt, notes.txt, and extra-NAME.md
(Markdown printed by the other bench programs, appended verbatim).
Only verified rows (the codec reproduced the mesh exactly) enter the comparisons.
"Draco best" is the smallest verified Draco encoding of the mesh at any level in either mode
(triangulated, or with polygons preserved). Python 3 standard library only.
"""
import csv
import math
import os
import re
import sys


def num(s, kind=float):
    try:
        return kind(s)
    except (TypeError, ValueError):
        return None


def load(run):
    with open(os.path.join(run, "meta.csv"), newline="") as f:
        meta = {r["mesh"]: r for r in csv.DictReader(f)}
    with open(os.path.join(run, "rows.csv"), newline="") as f:
        rows = [r for r in csv.DictReader(f) if r.get("codec") and r["codec"] != "codec"]
    for r in rows:
        for k in ("V", "F", "level", "bytes", "enc_kib", "dec_kib", "verified"):
            r[k] = num(r.get(k), int)
        for k in ("enc_ms", "dec_ms"):
            r[k] = num(r.get(k))
    def text(name):
        p = os.path.join(run, name)
        return open(p).read().strip().splitlines() if os.path.exists(p) else []
    return meta, rows, text("env.txt"), text("notes.txt")


def best(rows, key=lambda r: r["bytes"]):
    ok = [r for r in rows if r["verified"] == 1 and r["bytes"]]
    return min(ok, key=key) if ok else None


def label(r):
    if r["codec"].startswith("paired-"):
        return "%s (paired%s)" % ("Draco -cl %s" % r["level"] if r["codec"].startswith("paired-draco") else "sublift stream",
                                  ", 1 thread" if r["codec"].endswith("-1t") else "")
    if r["codec"] == "draco":
        return "Draco %s -cl %d" % ("polygons" if r["scheme"].endswith("poly") else "triangles", r["level"])
    return "sublift %s" % r["scheme"]


def fmt(x, spec="%.1f"):
    return "" if x is None else spec % x


def mib(k):
    return None if k is None or k < 0 else k / 1024.0


def derived(r, m, dbest, dtimed=None):
    """Figures of one row: bits/vertex, ratio to Draco best, throughput, and decode speed ratio against
    dtimed (the smallest Draco encoding that was timed; normally the same as dbest)."""
    V = r["V"] or 0
    dt = dtimed or dbest
    d = {
        "bpv": 8.0 * r["bytes"] / V if V and r["bytes"] else None,
        "ratio": r["bytes"] / dbest["bytes"] if dbest and r["bytes"] else None,
        "mvps": V / r["dec_ms"] / 1e3 if r["dec_ms"] else None,
        "speed": dt["dec_ms"] / r["dec_ms"] if dt and dt["dec_ms"] and r["dec_ms"] else None,
    }
    return d


def svg_report(meshes, meta, per_mesh, path):
    """Two panels: bits per vertex per mesh (grouped bars), decode time against vertex count (log-log)."""
    W, H1, H2, L, R = 1000, 430, 420, 70, 45
    out = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" font-size="12">'
           % (W, H1 + H2 + 40), '<rect width="100%" height="100%" fill="white"/>']
    series = [("sublift (best scheme)", "#1f77b4", lambda g: g["sub"]),
              ("Draco best (triangles)", "#d62728", lambda g: g["dtri"]),
              ("Draco, polygons preserved", "#ff9896", lambda g: g["dpoly"])]
    names = [m for m in meshes if any(f(per_mesh[m]) for _, _, f in series)]
    top, bot = 40, H1 - 110
    out.append('<text x="%d" y="22" font-size="15" font-weight="bold">Bits per vertex (lower is better)</text>' % L)
    vals = [8.0 * f(per_mesh[m])["bytes"] / per_mesh[m]["V"] for m in names for _, _, f in series if f(per_mesh[m])]
    ymax = max(vals) * 1.1 if vals else 1.0
    step = 10 ** math.floor(math.log10(ymax / 5)) if ymax > 0 else 1
    while ymax / step > 8:
        step *= 2
    y = 0.0
    while y <= ymax:
        py = bot - (bot - top) * y / ymax
        out.append('<line x1="%d" x2="%d" y1="%.1f" y2="%.1f" stroke="#ddd"/>' % (L, W - R, py, py))
        out.append('<text x="%d" y="%.1f" text-anchor="end">%g</text>' % (L - 5, py + 4, y))
        y += step
    if names:
        gw = (W - L - R) / len(names)
        bw = gw * 0.8 / len(series)
        for i, m in enumerate(names):
            g = per_mesh[m]
            for j, (_, color, f) in enumerate(series):
                r = f(g)
                if not r:
                    continue
                v = 8.0 * r["bytes"] / g["V"]
                x = L + i * gw + gw * 0.1 + j * bw
                py = bot - (bot - top) * v / ymax
                out.append('<rect x="%.1f" y="%.1f" width="%.1f" height="%.1f" fill="%s"><title>%s %s: %.2f bits/vertex</title></rect>'
                           % (x, py, bw, bot - py, color, m, label(r), v))
                out.append('<text x="%.1f" y="%.1f" font-size="9" text-anchor="middle">%.1f</text>' % (x + bw / 2, py - 2, v))
            cx = L + i * gw + gw / 2
            out.append('<text transform="translate(%.1f,%d) rotate(35)" font-size="11">%s</text>' % (cx - 10, bot + 14, m))
    out.append('<line x1="%d" x2="%d" y1="%d" y2="%d" stroke="black"/>' % (L, W - R, bot, bot))
    for j, (name, color, _) in enumerate(series):
        out.append('<rect x="%d" y="%d" width="12" height="12" fill="%s"/><text x="%d" y="%d">%s</text>'
                   % (L + 10 + 230 * j, H1 - 22, color, L + 26 + 230 * j, H1 - 12, name))

    # Panel 2: decode time vs vertex count.
    y0 = H1 + 20
    top, bot = y0 + 40, y0 + H2 - 70
    out.append('<text x="%d" y="%d" font-size="15" font-weight="bold">Decode time against vertex count (log-log; lower is faster; lines join one mesh at several levels)</text>' % (L, y0 + 22))
    pts = {}
    for name, color, f in (("sublift (best scheme)", "#1f77b4", lambda g: g["sub"]),
                           ("Draco best (timed levels)", "#d62728", lambda g: g["dtimed"])):
        p = sorted((per_mesh[m]["V"], f(per_mesh[m])["dec_ms"], m) for m in names if f(per_mesh[m]) and f(per_mesh[m])["dec_ms"])
        pts[name] = (color, p)
    allp = [q for _, p in pts.values() for q in p]
    if allp:
        vx = [q[0] for q in allp]
        ty = [q[1] for q in allp]
        x0, x1 = math.floor(math.log10(min(vx))), math.ceil(math.log10(max(vx)))
        t0, t1 = math.floor(math.log10(min(ty))), math.ceil(math.log10(max(ty)))
        x1 = max(x1, x0 + 1)
        t1 = max(t1, t0 + 1)
        def X(v):
            return L + (W - L - R) * (math.log10(v) - x0) / (x1 - x0)
        def Y(t):
            return bot - (bot - top) * (math.log10(t) - t0) / (t1 - t0)
        for e in range(x0, x1 + 1):
            out.append('<line x1="%.1f" x2="%.1f" y1="%d" y2="%d" stroke="#ddd"/><text x="%.1f" y="%d" text-anchor="middle">%s</text>'
                       % (X(10 ** e), X(10 ** e), top, bot, X(10 ** e), bot + 16, "{:,}".format(10 ** e)))
        for e in range(t0, t1 + 1):
            out.append('<line x1="%d" x2="%d" y1="%.1f" y2="%.1f" stroke="#ddd"/><text x="%d" y="%.1f" text-anchor="end">%g ms</text>'
                       % (L, W - R, Y(10 ** e), Y(10 ** e), L - 5, Y(10 ** e) + 4, 10 ** e))
        out.append('<text x="%d" y="%d" text-anchor="middle">vertices</text>' % ((L + W - R) // 2, bot + 34))
        for j, (name, (color, p)) in enumerate(pts.items()):
            # Lines join only a scaling family (the same mesh at several levels: NAME-<levels>).
            fam = {}
            for v, t, m in p:
                fam.setdefault(re.sub(r"-\d+$", "", m), []).append((v, t))
            for q in fam.values():
                if len(q) > 1:
                    out.append('<polyline fill="none" stroke="%s" stroke-opacity="0.6" points="%s"/>'
                               % (color, " ".join("%.1f,%.1f" % (X(v), Y(t)) for v, t in sorted(q))))
            for v, t, m in p:
                out.append('<circle cx="%.1f" cy="%.1f" r="4" fill="%s"><title>%s: %s vertices, %.3f ms</title></circle>'
                           % (X(v), Y(t), color, m, "{:,}".format(v), t))
            out.append('<circle cx="%d" cy="%d" r="5" fill="%s"/><text x="%d" y="%d">%s</text>'
                       % (L + 16 + 230 * j, y0 + H2 - 22, color, L + 26 + 230 * j, y0 + H2 - 18, name))
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: report.py RUN_DIR OUT_DIR")
    run, outdir = sys.argv[1], sys.argv[2]
    meta, rows, env, notes = load(run)
    meshes = list(meta.keys())
    per_mesh = {}
    for m in meshes:
        mr = [r for r in rows if r["mesh"] == m]
        dr = [r for r in mr if r["codec"] == "draco"]
        g = {
            "V": num(meta[m]["V"], int), "F": num(meta[m]["F"], int), "rows": mr,
            "dbest": best(dr),
            "dtimed": best([r for r in dr if r["dec_ms"]]),
            "dtri": best([r for r in dr if not r["scheme"].endswith("poly")]),
            "dpoly": best([r for r in dr if r["scheme"].endswith("poly")]),
            "sub": best([r for r in mr if r["codec"] == "sublift"]),
            "pd": best([r for r in mr if r["codec"] == "paired-draco" and r["dec_ms"] and r["dec_ms"] > 0]),
            "ps": best([r for r in mr if r["codec"] == "paired-sublift" and r["dec_ms"] and r["dec_ms"] > 0]),
            "pd1": best([r for r in mr if r["codec"] == "paired-draco-1t" and r["dec_ms"] and r["dec_ms"] > 0]),
            "ps1": best([r for r in mr if r["codec"] == "paired-sublift-1t" and r["dec_ms"] and r["dec_ms"] > 0]),
            "bad": [r for r in mr if r["verified"] != 1],
        }
        per_mesh[m] = g
    os.makedirs(outdir, exist_ok=True)

    # bench.csv: every row, with the derived columns.
    cols = ["mesh", "V", "F", "codec", "scheme", "level", "bytes", "bits_per_vertex", "ratio_vs_draco_best",
            "enc_ms", "dec_ms", "dec_mvertices_per_s", "enc_peak_kib", "dec_peak_kib", "dec_speed_vs_draco_best",
            "raw", "gzip", "xz", "verified"]
    with open(os.path.join(outdir, "bench.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for m in meshes:
            g, mt = per_mesh[m], meta[m]
            extra = []
            if mt.get("cli_bytes"):
                extra.append({"codec": "draco-cli", "mesh": m, "V": g["V"], "F": g["F"], "scheme": "edgebreaker",
                              "level": 10, "bytes": int(mt["cli_bytes"]), "enc_ms": None, "dec_ms": None,
                              "enc_kib": None, "dec_kib": None, "verified": num(mt.get("cli_verified"), int)})
            for r in g["rows"] + extra:
                d = derived(r, m, g["dbest"], g["dtimed"])
                w.writerow([m, r["V"], r["F"], r["codec"], r["scheme"], r["level"], r["bytes"], fmt(d["bpv"], "%.3f"),
                            fmt(d["ratio"], "%.4f"), fmt(r["enc_ms"], "%.3f"), fmt(r["dec_ms"], "%.3f"),
                            fmt(d["mvps"], "%.3f"), "" if r["enc_kib"] is None or r["enc_kib"] < 0 else r["enc_kib"],
                            "" if r["dec_kib"] is None or r["dec_kib"] < 0 else r["dec_kib"], fmt(d["speed"], "%.3f"),
                            mt["raw"], mt["gzip"], mt["xz"], r["verified"]])

    # bench.md
    L = ["# sublift vs Draco: lossless integer meshes", ""]
    L += ["Generated by `make bench` (bench/run.sh); do not edit. " + "; ".join(env), ""]
    L += ["Every figure below comes from an encoding that was decoded and compared with the input (positions as a "
          "multiset, faces as position tuples up to rotation, orientation kept). Draco runs in process with an int32 "
          "position attribute (no quantization), Edgebreaker, speed = 10 - level as `draco_encoder -cl` does. "
          "**Draco best** = smallest Draco encoding over levels 0..10 and both modes (triangulated; polygons "
          "preserved via the added_edges attribute). Ratio = sublift bytes / Draco best bytes (< 1: sublift is "
          "smaller). Decode speed = Draco best decode time / this decode time (> 1: faster than Draco); in the "
          "summary, **paired** = the same ratio with Draco best and the stream `sublift encode` writes by default "
          "decoded alternately in one process (bx_draco --pair), so both best times come from the same minutes; "
          "sublift with its default threads (a second thread builds Loop levels' weights when more than one CPU is "
          "online), and again on one thread (**paired, 1 thread**; Draco's decoder has one). "
          "Times: best of N after a warm-up, in process; peak memory = growth of peak RSS during one call "
          "(forked child). raw / gzip / xz: the binary int32 PLY file, `gzip -9`, `xz -9`.", ""]
    if notes:
        L += ["Notes from this run:", ""] + ["- " + n for n in notes] + [""]
    L += ["## Summary: best sublift scheme against Draco best", ""]
    L += ["| mesh | V | F | sublift best | bytes | bits/V | Draco best | bytes | bits/V | ratio | dec ms sublift | dec ms Draco | decode speed | paired: dec ms sublift / Draco | decode speed, paired | paired, 1 thread | draco_encoder -cl 10 |",
          "|---|---:|---:|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for m in meshes:
        g, mt = per_mesh[m], meta[m]
        s, d = g["sub"], g["dbest"]
        cli = mt.get("cli_bytes") or ""
        if cli and mt.get("cli_verified") != "1":
            cli += " (NOT lossless)"
        pd, ps = g["pd"], g["ps"]
        paired = pd["dec_ms"] / ps["dec_ms"] if pd and ps else None
        paired1 = g["pd1"]["dec_ms"] / g["ps1"]["dec_ms"] if g["pd1"] and g["ps1"] else None
        L.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            m, g["V"], g["F"], s["scheme"] if s else "—", s["bytes"] if s else "", fmt(derived(s, m, d, g["dtimed"])["bpv"], "%.2f") if s else "",
            label(d) if d else "—", d["bytes"] if d else "", fmt(derived(d, m, d)["bpv"], "%.2f") if d else "",
            fmt(derived(s, m, d, g["dtimed"])["ratio"], "%.3f") if s and d else "", fmt(s["dec_ms"], "%.2f") if s else "",
            fmt(g["dtimed"]["dec_ms"], "%.2f") if g["dtimed"] else "", fmt(derived(s, m, d, g["dtimed"])["speed"], "%.2f×") if s and d else "",
            "%.2f / %.2f" % (ps["dec_ms"], pd["dec_ms"]) if paired else "", fmt(paired, "%.2f×"), fmt(paired1, "%.2f×"), cli))
    cmp = [derived(per_mesh[m]["sub"], m, per_mesh[m]["dbest"], per_mesh[m]["dtimed"]) for m in meshes
           if per_mesh[m]["sub"] and per_mesh[m]["dbest"]]
    smaller = sum(1 for d in cmp if d["ratio"] is not None and d["ratio"] < 1)
    faster = sum(1 for d in cmp if d["speed"] is not None and d["speed"] > 1)
    pairs = [per_mesh[m]["pd"]["dec_ms"] / per_mesh[m]["ps"]["dec_ms"] for m in meshes if per_mesh[m]["pd"] and per_mesh[m]["ps"]]
    pairs1 = [per_mesh[m]["pd1"]["dec_ms"] / per_mesh[m]["ps1"]["dec_ms"] for m in meshes
              if per_mesh[m]["pd1"] and per_mesh[m]["ps1"]]
    L += ["", "sublift (best scheme) is smaller than Draco best on %d of %d meshes and decodes faster on %d of %d "
          "(paired: %d of %d; paired, 1 thread: %d of %d). Meshes without a sublift row: no scheme applied or none "
          "reproduced the mesh (see below)."
          % (smaller, len(cmp), faster, len(cmp), sum(1 for x in pairs if x > 1), len(pairs),
             sum(1 for x in pairs1 if x > 1), len(pairs1))]
    L += ["", "## All schemes", ""]
    L += ["| mesh | V | F | codec / scheme | bytes | bits/V | ratio | enc ms | dec ms | dec M vert/s | peak MiB enc / dec | decode speed | raw | gzip | xz |",
          "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for m in meshes:
        g, mt = per_mesh[m], meta[m]
        show = sorted([r for r in g["rows"] if r["codec"] == "sublift" and r["verified"] == 1], key=lambda r: r["bytes"])
        for r in (g["dtri"], g["dpoly"]):
            if r:
                show.append(r)
        d7 = [r for r in g["rows"] if r["codec"] == "draco" and r["level"] == 7 and r["scheme"] == "edgebreaker" and r["verified"] == 1]
        show += [r for r in d7 if r is not g["dtri"]]
        for r in show:
            d = derived(r, m, g["dbest"], g["dtimed"])
            L.append("| %s | %s | %s | %s | %d | %s | %s | %s | %s | %s | %s / %s | %s | %s | %s | %s |" % (
                m, g["V"], g["F"], label(r), r["bytes"], fmt(d["bpv"], "%.2f"), fmt(d["ratio"], "%.3f"),
                fmt(r["enc_ms"], "%.2f"), fmt(r["dec_ms"], "%.2f"), fmt(d["mvps"], "%.1f"),
                fmt(mib(r["enc_kib"]), "%.1f"), fmt(mib(r["dec_kib"]), "%.1f"), fmt(d["speed"], "%.2f×"),
                mt["raw"], mt["gzip"], mt["xz"]))
        for r in g["bad"]:
            L.append("| %s | %s | %s | %s | %s | **NOT LOSSLESS** | | | | | | | | | |" % (m, g["V"], g["F"], label(r), r["bytes"]))
    # Draco by level (bytes), both modes.
    L += ["", "## Draco bytes by compression level", "",
          "| mesh | mode | " + " | ".join("cl %d" % i for i in range(11)) + " |", "|---|---|" + "---:|" * 11]
    for m in meshes:
        for mode in ("edgebreaker", "edgebreaker-poly"):
            by = {r["level"]: r for r in per_mesh[m]["rows"] if r["codec"] == "draco" and r["scheme"] == mode}
            if by:
                L.append("| %s | %s | %s |" % (m, "polygons" if mode.endswith("poly") else "triangles", " | ".join(
                    ("%d" % by[i]["bytes"] if by[i]["verified"] == 1 else "FAIL") if i in by else "" for i in range(11))))
    L += ["", "![bits per vertex and decode time](bench.svg)", ""]
    for fn in sorted(os.listdir(run)):
        if fn.startswith("extra-") and fn.endswith(".md"):
            body = open(os.path.join(run, fn)).read().strip()
            L += ["## bench/%s.c" % fn[len("extra-"):-3], "", body if body else "(no output)", ""]
    with open(os.path.join(outdir, "bench.md"), "w") as f:
        f.write("\n".join(L) + "\n")
    svg_report(meshes, meta, per_mesh, os.path.join(outdir, "bench.svg"))
    # A sublift encoding that does not reproduce its mesh is a failure of this project; Draco's are reported
    # (marked NOT LOSSLESS in the tables, excluded from "Draco best") but do not fail the run.
    bad = sum(1 for g in per_mesh.values() for r in g["bad"] if r["codec"].endswith("sublift"))
    dbad = sum(1 for g in per_mesh.values() for r in g["bad"] if not r["codec"].endswith("sublift")) + \
        sum(1 for m in meshes if meta[m].get("cli_verified") == "0")
    if dbad:
        print("report.py: %d Draco encodings did not reproduce their mesh (marked in the tables)" % dbad, file=sys.stderr)
    if bad:
        print("report.py: %d sublift encodings did not reproduce their mesh" % bad, file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
