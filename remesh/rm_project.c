/* rm_project.c -- safeguarded Newton projection onto F = iso.
 * Phase 1: Newton along the current gradient, p <- p - (F - iso) grad / |grad|^2, each step capped at maxStep
 * (and at the caller's reach) and accepted only while |F - iso| decreases. Phase 2 (when Newton stalls,
 * diverges, meets a vanishing gradient, leaves the domain or converges farther away than reach): from the
 * starting point, find the nearest crossing of the iso value within reach, 4 reach, 16 reach, ... on the
 * gradient line, else on the hint line (the mesh normal), and solve on that bracket by Newton on the
 * directional derivative with bisection whenever Newton leaves the bracket. */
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

/* Root of f(t) = F(p0 + t d) - iso on the bracket [a, b] (f(a), f(b) of opposite signs): Newton on the
 * directional derivative, bisection whenever Newton leaves the bracket. */
static int lineSolve(const rm_Field *f, double iso, double tolAbs, const double p0[3], const double d[3], double a,
                     double fa, double b, double fb, double p[3], double *res) {
  double x = fabs(fa) < fabs(fb) ? a : b, fx, dfx, gx;
  for (int it = 0; it < 200; it++) {
    if (lineEval(f, iso, p0, d, x, &fx, &dfx, &gx)) return 0;
    if (gx > 0 && fabs(fx) / gx <= tolAbs) break;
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
      if (lineEval(f, iso, p0, d, x, &fx, &dfx, &gx)) return 0;
      break;
    }
    x = nx;
  }
  for (int k = 0; k < 3; k++) p[k] = p0[k] + x * d[k];
  *res = gx > 0 ? fabs(fx) / gx : HUGE_VAL;
  return *res <= tolAbs;
}

/* Nearest crossing of the iso value on the line p + t dir, |t| <= reach (both directions, 32 samples),
 * then lineSolve on that bracket. */
static int bracketSolve(const rm_Field *f, double iso, double tolAbs, const double dir[3], double reach, double p[3],
                        double *res) {
  double dn = sqrt(dot3(dir, dir)), v, g[3];
  if (!(dn > 0) || !isfinite(dn) || !(reach > 0)) return 0;
  double d[3] = {dir[0] / dn, dir[1] / dn, dir[2] / dn}, p0[3] = {p[0], p[1], p[2]};
  if (f->eval(f, p0, &v, g) || !isfinite(v)) return 0;
  double r0 = v - iso, fl[2] = {r0, r0}, tl[2] = {0, 0}, ft, dft, gt;
  const int steps = 16;
  for (int i = 1; i <= steps; i++)
    for (int side = 0; side < 2; side++) {
      double t = (side ? -reach : reach) * i / steps;
      if (lineEval(f, iso, p0, d, t, &ft, &dft, &gt)) continue;
      if ((ft > 0) != (fl[side] > 0) || ft == 0)
        return lineSolve(f, iso, tolAbs, p0, d, tl[side], fl[side], t, ft, p, res);
      tl[side] = t;
      fl[side] = ft;
    }
  return 0;
}

int rm_projectNear(const rm_Field *f, double iso, const rm_ProjectOpts *opts, double p[3], const double dir[3],
                   double reach, double *res) {
  rm_ProjectOpts o;
  rm_defaultProjectOpts(&o, f);
  if (opts) {
    if (opts->maxIter > 0) o.maxIter = opts->maxIter;
    if (opts->tol > 0) o.tol = opts->tol;
    if (opts->maxStep > 0) o.maxStep = opts->maxStep;
  }
  const double farthest = 8 * o.maxStep; /* the bbox diagonal by default */
  if (reach > 0 && isfinite(reach)) o.maxStep = fmin(o.maxStep, reach);
  else reach = o.maxStep;
  const double tolAbs = o.tol * (f->unit > 0 ? f->unit : 1.0);
  double v, g[3];
  *res = HUGE_VAL;
  if (f->eval(f, p, &v, g) || !isfinite(v)) return 0;
  double r = v - iso, gg = dot3(g, g), start[3] = {p[0], p[1], p[2]}, travel = HUGE_VAL;
  for (int it = 0;; it++) {
    double gn = sqrt(gg);
    if (gn > 0 && isfinite(gn)) {
      *res = fabs(r) / gn;
      if (*res <= tolAbs) {
        double dx = p[0] - start[0], dy = p[1] - start[1], dz = p[2] - start[2];
        travel = sqrt(dx * dx + dy * dy + dz * dz);
        if (travel <= reach) return 1;
        break; /* converged, but far away: prefer a nearer crossing if there is one */
      }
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
  /* Fallbacks from the starting point, at growing distances (reach x 1, 4, 16, ...): the nearest crossing
   * on the gradient line, then on the hint line; Newton's far result wins once the distance covers it. */
  double gs[3], vs;
  const double *dirs[2] = {NULL, dir};
  if (f->eval(f, start, &vs, gs) == 0) dirs[0] = gs;
  for (double R = reach;; R *= 4) {
    if (travel <= R) return 1; /* p holds Newton's converged point */
    for (int k = 0; k < 2; k++) {
      if (!dirs[k]) continue;
      double q[3] = {start[0], start[1], start[2]}, rb = HUGE_VAL;
      if (bracketSolve(f, iso, tolAbs, dirs[k], R, q, &rb)) {
        p[0] = q[0];
        p[1] = q[1];
        p[2] = q[2];
        *res = rb;
        return 1;
      }
    }
    if (R >= farthest) break;
  }
  return travel < HUGE_VAL;
}

int rm_project(const rm_Field *f, double iso, const rm_ProjectOpts *opts, double p[3], double *res) {
  return rm_projectNear(f, iso, opts, p, NULL, 0, res);
}

int rm_projectLine(const rm_Field *f, double iso, const rm_ProjectOpts *opts, const double p0[3], const double dir[3],
                   double reach, double *t, double *res) {
  const double tolAbs = (opts && opts->tol > 0 ? opts->tol : 1e-9) * (f->unit > 0 ? f->unit : 1.0);
  double dn = sqrt(dot3(dir, dir));
  *t = 0;
  *res = HUGE_VAL;
  if (!(dn > 0) || !isfinite(dn) || !(reach > 0)) return 0;
  const double d[3] = {dir[0] / dn, dir[1] / dn, dir[2] / dn};
  /* Newton on the line first: it lands on the nearest crossing whenever the surface is locally flat */
  double x = 0, fx, dfx, gx;
  for (int it = 0; it < 30; it++) {
    if (lineEval(f, iso, p0, d, x, &fx, &dfx, &gx)) break;
    if (gx > 0 && fabs(fx) / gx <= tolAbs) {
      *t = x / dn;
      *res = fabs(fx) / gx;
      return 1;
    }
    if (!(fabs(dfx) > 0.3 * gx)) break; /* the line runs nearly along the surface */
    x -= fx / dfx;
    if (!(fabs(x) <= reach * dn)) break;
  }
  double q[3] = {p0[0], p0[1], p0[2]};
  if (!bracketSolve(f, iso, tolAbs, d, reach * dn, q, res)) return 0;
  *t = dot3((const double[3]){q[0] - p0[0], q[1] - p0[1], q[2] - p0[2]}, d) / dn;
  return 1;
}
