/* rm_project.c -- safeguarded Newton projection onto F = iso.
 * Phase 1: Newton along the current gradient, p <- p - (F - iso) grad / |grad|^2, each step capped at maxStep
 * and accepted only while |F - iso| decreases. Phase 2 (when Newton stalls, diverges or leaves the domain):
 * 1D root finding on the line through the best point along its gradient: expand a bracket of the iso value,
 * then Newton on the directional derivative with bisection whenever Newton leaves the bracket. */
#include <math.h>
#include "remesh.h"

void rm_defaultProjectOpts(rm_ProjectOpts *o, const rm_Field *f) {
  o->maxIter = 20;
  o->tol = 1e-9;
  double d2 = 0;
  for (int k = 0; k < 3; k++) {
    double e = f->bbox[k + 3] - f->bbox[k];
    d2 += e * e;
  }
  o->maxStep = d2 > 0 && isfinite(d2) ? sqrt(d2) / 8 : 1.0;
}

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* f(t) = F(p0 + t d) - iso and f'(t) = grad . d; returns 0 on success. */
static int lineEval(const rm_Field *f, double iso, const double p0[3], const double d[3], double t, double *ft,
                    double *dft, double *gnorm) {
  double q[3] = {p0[0] + t * d[0], p0[1] + t * d[1], p0[2] + t * d[2]}, v, g[3];
  if (f->eval(f, q, &v, g) || !isfinite(v)) return 1;
  *ft = v - iso;
  *dft = dot3(g, d);
  *gnorm = sqrt(dot3(g, g));
  return 0;
}

static int bracketSolve(const rm_Field *f, double iso, double tolAbs, double maxStep, double p[3], double *res) {
  double v, g[3];
  if (f->eval(f, p, &v, g)) return 0;
  double gn = sqrt(dot3(g, g)), r0 = v - iso;
  if (!(gn > 0) || !isfinite(gn)) return 0;
  double d[3] = {g[0] / gn, g[1] / gn, g[2] / gn};
  double p0[3] = {p[0], p[1], p[2]};
  /* f'(0) = gn > 0, so the root lies at t < 0 when r0 > 0 and at t > 0 when r0 < 0. */
  double sgn = r0 > 0 ? -1.0 : 1.0;
  double t = fmin(fabs(r0) / gn, maxStep);
  if (!(t > 0)) t = tolAbs;
  double a = 0, fa = r0, b = 0, fb = 0, dfb, gb;
  int found = 0;
  for (int i = 0; i < 60 && t <= 64 * maxStep; i++, t *= 1.6) {
    double tt = sgn * t;
    if (lineEval(f, iso, p0, d, tt, &fb, &dfb, &gb)) break;
    if ((fb > 0) != (fa > 0) || fb == 0) {
      b = tt;
      found = 1;
      break;
    }
    a = tt; /* still on the same side: move the near end of the bracket */
    fa = fb;
  }
  if (!found) return 0;
  /* Safeguarded Newton on [a, b] (unordered), f(a) and f(b) of opposite signs. */
  double x = fabs(fa) < fabs(fb) ? a : b, fx, dfx, gx;
  for (int it = 0; it < 200; it++) {
    if (lineEval(f, iso, p0, d, x, &fx, &dfx, &gx)) return 0;
    if (gx > 0 && fabs(fx) / gx <= tolAbs) {
      for (int k = 0; k < 3; k++) p[k] = p0[k] + x * d[k];
      *res = fabs(fx) / gx;
      return 1;
    }
    if ((fx > 0) == (fa > 0)) {
      a = x;
      fa = fx;
    } else {
      b = x;
      fb = fx;
    }
    double lo = fmin(a, b), hi = fmax(a, b), nx = dfx != 0 ? x - fx / dfx : lo - 1;
    if (!(nx > lo && nx < hi)) nx = 0.5 * (a + b);
    if (hi - lo <= tolAbs * 1e-6 || nx == x) {
      x = nx;
      break;
    }
    x = nx;
  }
  if (lineEval(f, iso, p0, d, x, &fx, &dfx, &gx)) return 0;
  for (int k = 0; k < 3; k++) p[k] = p0[k] + x * d[k];
  *res = gx > 0 ? fabs(fx) / gx : HUGE_VAL;
  return *res <= tolAbs;
}

int rm_project(const rm_Field *f, double iso, const rm_ProjectOpts *opts, double p[3], double *res) {
  rm_ProjectOpts o;
  rm_defaultProjectOpts(&o, f);
  if (opts) {
    if (opts->maxIter > 0) o.maxIter = opts->maxIter;
    if (opts->tol > 0) o.tol = opts->tol;
    if (opts->maxStep > 0) o.maxStep = opts->maxStep;
  }
  const double tolAbs = o.tol * (f->unit > 0 ? f->unit : 1.0);
  double v, g[3];
  *res = HUGE_VAL;
  if (f->eval(f, p, &v, g) || !isfinite(v)) return 0;
  double r = v - iso, gg = dot3(g, g);
  for (int it = 0;; it++) {
    double gn = sqrt(gg);
    if (gn > 0 && isfinite(gn)) {
      *res = fabs(r) / gn;
      if (*res <= tolAbs) return 1;
    }
    if (it >= o.maxIter || !(gn > 0) || !isfinite(gn)) break;
    double s = -r / gg, len = fabs(r) / gn;
    if (len > o.maxStep) s *= o.maxStep / len;
    double q[3] = {p[0] + s * g[0], p[1] + s * g[1], p[2] + s * g[2]}, vq, gq[3];
    if (f->eval(f, q, &vq, gq) || !isfinite(vq)) break;
    double rq = vq - iso;
    if (!(fabs(rq) < fabs(r))) break; /* Newton did not improve: switch to the bracketed search */
    p[0] = q[0];
    p[1] = q[1];
    p[2] = q[2];
    r = rq;
    g[0] = gq[0];
    g[1] = gq[1];
    g[2] = gq[2];
    gg = dot3(g, g);
  }
  double q[3] = {p[0], p[1], p[2]}, rb = HUGE_VAL;
  if (bracketSolve(f, iso, tolAbs, o.maxStep, q, &rb)) {
    p[0] = q[0];
    p[1] = q[1];
    p[2] = q[2];
    *res = rb;
    return 1;
  }
  if (rb < *res && isfinite(rb)) { /* keep the better of the two non-converged points */
    p[0] = q[0];
    p[1] = q[1];
    p[2] = q[2];
    *res = rb;
  }
  return 0;
}
