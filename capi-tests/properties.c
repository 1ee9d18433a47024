/* Property-based tests through the C ABI, as a legacy FE code uses it (its own K, its
 * own contact nodes and frames):
 *
 * 1. The defect of issue 12: two coupled nodes with rotated frames, one with a
 *    constrained global component in its tangent plane. Every increment that returns
 *    OK must satisfy the contact conditions with the displacement the library reports
 *    (fretting_get_displacement); a constrained component along a normal is refused.
 * 2. Random models (1 to 8 nodes, random SPD K with coupling and interior DOFs, random
 *    rotated left- and right-handed frames, random constrained components, gaps,
 *    weights, mu 0 to 2, wear 0 to strong, 0- or 1-based full or upper CSR, random
 *    foundation paths with reversals): the same conditions after every OK increment;
 *    a failed increment leaves the checkpoint image of the state unchanged. These run
 *    one backward-Euler increment per call (`paper_steps`); a quarter of the models
 *    run again with the default options (each call sub-divided to the accuracy), where
 *    the state's conditions (equilibrium, no penetration, complementarity, the cone)
 *    are checked and the slip direction and Archard's increment are not (they are of
 *    the last sub-increment, not of the call).
 * 3. Malformed input: each random model with one argument corrupted (NaN, Inf,
 *    negative, out of range, index base mixed up, asymmetric K, duplicated DOF, absurd
 *    sizes) is refused with a non-OK status and a message, and the process survives.
 *
 * Tolerances (the Rust property test states the same): TOL_U = 1e-8 U, TOL_F = 1e-8
 * K_max U with U = 1e-5 m the displacement scale of the paths; P_T along the slip within
 * TOL_F and the angle 1e-9 U / |slip|. Equilibrium K u + C^T P = 0 to 1e-9.
 *
 *   properties [CASES [SEED]]     (default 2000 cases, seed 20261214)
 * A failing case prints its seed; `properties 1 SEED` reruns it alone. */
#include "common.h"

static uint64_t rng_state;
static uint64_t rng_u64(void) {
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return rng_state * 0x2545F4914F6CDD1DULL;
}
static double unit(void) { return (double)(rng_u64() >> 11) / 9007199254740992.0; }
static double range(double a, double b) { return a + (b - a) * unit(); }
static int below(int n) { return (int)(rng_u64() % (uint64_t)n); }

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void normalise(double *v) {
  double n = sqrt(dot3(v, v));
  for (int k = 0; k < 3; k++) v[k] /= n;
}
/* v minus its part along the unit vector a. */
static void orthogonalise(double *v, const double *a) {
  double d = dot3(v, a);
  for (int k = 0; k < 3; k++) v[k] -= d * a[k];
  normalise(v);
}
static void random_unit(double *v) {
  do {
    for (int k = 0; k < 3; k++) v[k] = range(-1, 1);
  } while (dot3(v, v) < 0.01 || dot3(v, v) > 1);
  normalise(v);
}

#define MAX_NODES 8
#define MAX_DOFS (3 * MAX_NODES + 6)
#define MAX_STEPS 24
#define SCALE_U 1e-5

typedef struct {
  int n_dofs, nc, upper, base, steps;
  double k[MAX_DOFS * MAX_DOFS];
  int64_t node_dofs[3 * MAX_NODES]; /* 0-based, -1 constrained */
  double frames[9 * MAX_NODES], gaps[MAX_NODES], weights[MAX_NODES], mu, wear;
  double path[MAX_STEPS][3];
  int must_refuse; /* node with a constrained component along its normal, or -1 */
} Case;

/* CSR of the case (full or upper, with its index base) into caller arrays. */
static int64_t csr(const Case *c, int64_t *rp, int64_t *ci, double *v) {
  int64_t e = 0;
  rp[0] = c->base;
  for (int r = 0; r < c->n_dofs; r++) {
    for (int col = 0; col < c->n_dofs; col++) {
      if (!c->upper || col >= r) {
        ci[e] = col + c->base;
        v[e++] = c->k[r * c->n_dofs + col];
      }
    }
    rp[r + 1] = e + c->base;
  }
  return e;
}

static void random_case(Case *c) {
  memset(c, 0, sizeof *c);
  c->nc = 1 + below(MAX_NODES);
  c->must_refuse = -1;
  int n = 0;
  for (int i = 0; i < c->nc; i++) {
    double roll = unit();
    int con[3] = {0, 0, 0}, ncon = roll < 0.6 ? 0 : roll < 0.9 ? 1 : 2;
    if (ncon == 1) con[below(3)] = 1;
    if (ncon == 2) { con[0] = con[1] = con[2] = 1; con[below(3)] = 0; }
    double *f = c->frames + 9 * i, nrm[3], t[3];
    int bad = ncon > 0 && unit() < 0.1;
    random_unit(nrm);
    if (!bad) {
      for (int x = 0; x < 3; x++) if (con[x]) { double e[3] = {0, 0, 0}; e[x] = 1; orthogonalise(nrm, e); }
    } else {
      for (int x = 0; x < 3; x++) if (con[x] && fabs(nrm[x]) > 1e-6 && c->must_refuse < 0) c->must_refuse = i;
    }
    random_unit(t);
    orthogonalise(t, nrm);
    double sgn = unit() < 0.5 ? 1 : -1;
    double o[3] = {sgn * (nrm[1] * t[2] - nrm[2] * t[1]), sgn * (nrm[2] * t[0] - nrm[0] * t[2]), sgn * (nrm[0] * t[1] - nrm[1] * t[0])};
    memcpy(f, nrm, sizeof nrm); memcpy(f + 3, t, sizeof t); memcpy(f + 6, o, sizeof o);
    for (int x = 0; x < 3; x++) c->node_dofs[3 * i + x] = con[x] ? -1 : n++;
  }
  n += below(7);
  c->n_dofs = n;
  int perm[MAX_DOFS];
  for (int a = 0; a < n; a++) perm[a] = a;
  for (int a = n - 1; a > 0; a--) { int b = below(a + 1), s = perm[a]; perm[a] = perm[b]; perm[b] = s; }
  for (int i = 0; i < 3 * c->nc; i++) if (c->node_dofs[i] >= 0) c->node_dofs[i] = perm[c->node_dofs[i]];
  double s = pow(10, range(8, 10)), a[MAX_DOFS * MAX_DOFS];
  for (int i = 0; i < n * n; i++) a[i] = range(-1, 1);
  for (int r = 0; r < n; r++)
    for (int col = 0; col < n; col++) {
      double v = 0;
      for (int j = 0; j < n; j++) v += a[r * n + j] * a[col * n + j];
      c->k[r * n + col] = s * (v / n + (r == col));
    }
  for (int i = 0; i < c->nc; i++) {
    c->gaps[i] = range(-0.3, 1.0) * SCALE_U;
    c->weights[i] = pow(10, range(-5, -3));
  }
  c->mu = unit() < 0.2 ? 0 : range(0, 2);
  int w = below(3);
  c->wear = w == 0 ? 0 : w == 1 ? pow(10, range(-14, -11)) : pow(10, range(-11, -9));
  c->upper = below(2);
  c->base = below(2);
  c->steps = 5 + below(MAX_STEPS - 5);
  double d[3] = {0, 0, 0};
  for (int k = 0; k < c->steps; k++) {
    d[0] += range(-0.6, 1.0) * 0.4 * SCALE_U;
    if (d[0] < -0.5 * SCALE_U) d[0] = -0.5 * SCALE_U;
    if (d[0] > 2.0 * SCALE_U) d[0] = 2.0 * SCALE_U;
    d[1] += range(-1, 1) * 0.5 * SCALE_U;
    d[2] += range(-1, 1) * 0.5 * SCALE_U;
    memcpy(c->path[k], d, sizeof d);
  }
}

/* 0: one backward-Euler increment per call, every law of the increment checked; 1: the
 * default options (each call sub-divided to the accuracy), where the increment's slip
 * and wear are those of its last sub-increment, so only the state's conditions are. */
static int adaptive = 0;

static FrettingStatus create(const Case *c, FrettingSolver **h) {
  static int64_t rp[MAX_DOFS + 1], ci[MAX_DOFS * MAX_DOFS], nd[3 * MAX_NODES];
  static double v[MAX_DOFS * MAX_DOFS];
  csr(c, rp, ci, v);
  for (int i = 0; i < 3 * c->nc; i++) nd[i] = c->node_dofs[i] < 0 ? c->base - 1 : c->node_dofs[i] + c->base;
  /* One increment per call: the laws checked are those of each backward-Euler step. */
  FrettingOptions o = paper_steps();
  if (adaptive) OK(fretting_options_default(&o));
  return fretting_create(c->n_dofs, rp, ci, v, c->upper, c->base, c->nc, nd, c->frames, c->gaps, c->weights, c->mu, c->wear, &o, h);
}

/* The frame displacement (n, t, o) of node i from the full field u. */
static void frame_u(const Case *c, const double *u, int i, double *out) {
  double g[3];
  for (int x = 0; x < 3; x++) g[x] = c->node_dofs[3 * i + x] < 0 ? 0 : u[c->node_dofs[3 * i + x]];
  for (int a = 0; a < 3; a++) out[a] = dot3(c->frames + 9 * i + 3 * a, g);
}

/* Checks the increment k just accepted; prev_u/prev_d hold the previous accepted
 * increment's frame displacements and foundation; prev_w its wear. Returns NULL or
 * a static description of the violation. */
static const char *check(const Case *c, FrettingSolver *h, int k, double (*prev_u)[3], const double *prev_d, const double *prev_w, double kmax) {
  static char msg[256];
  double p[3 * MAX_NODES], wear[MAX_NODES], u[MAX_DOFS], slip[2 * MAX_NODES], pr[MAX_NODES];
  int32_t st[MAX_NODES];
  double tol_u = 1e-8 * SCALE_U, tol_f = 1e-8 * kmax * SCALE_U;
  if (fretting_get_state(h, c->nc, p, pr, slip, wear, st) != FRETTING_STATUS_OK) return "get_state failed";
  if (fretting_get_displacement(h, NULL, u, c->n_dofs) != FRETTING_STATUS_OK) return "get_displacement failed";
  /* Equilibrium K u + C^T P = 0 (no body load). */
  double r[MAX_DOFS], scale = 0;
  for (int a = 0; a < c->n_dofs; a++) {
    r[a] = 0;
    for (int b = 0; b < c->n_dofs; b++) r[a] += c->k[a * c->n_dofs + b] * u[b];
  }
  for (int i = 0; i < c->nc; i++)
    for (int x = 0; x < 3; x++) {
      int d = (int)c->node_dofs[3 * i + x];
      if (d < 0) continue;
      double f = 0;
      for (int a = 0; a < 3; a++) f += c->frames[9 * i + 3 * a + x] * p[3 * i + a];
      r[d] += f;
      if (fabs(f) > scale) scale = fabs(f);
    }
  for (int a = 0; a < c->n_dofs; a++)
    if (fabs(r[a]) > 1e-9 * scale + 1e-300) { snprintf(msg, sizeof msg, "equilibrium row %d off by %g of %g", a, r[a], scale); return msg; }
  const double *d = c->path[k];
  for (int i = 0; i < c->nc; i++) {
    double un[3];
    frame_u(c, u, i, un);
    double pn = p[3 * i], pt0 = p[3 * i + 1], pt1 = p[3 * i + 2];
    double gap = c->gaps[i] + wear[i] - d[0] - un[0];
    double cone = c->mu * (pn > 0 ? pn : 0), ptn = hypot(pt0, pt1);
    if (gap < -tol_u) { snprintf(msg, sizeof msg, "node %d penetrates by %g m with P_n = %g", i, -gap, pn); return msg; }
    if (pn < -tol_f) { snprintf(msg, sizeof msg, "node %d has P_n = %g < 0", i, pn); return msg; }
    if (pn > tol_f && gap > tol_u) { snprintf(msg, sizeof msg, "node %d is open by %g m but carries P_n = %g", i, gap, pn); return msg; }
    if (ptn > cone + tol_f) { snprintf(msg, sizeof msg, "node %d: |P_T| = %g > mu P_n = %g", i, ptn, cone); return msg; }
    double s0 = (un[1] - d[1]) - (prev_u[i][1] - prev_d[1]), s1 = (un[2] - d[2]) - (prev_u[i][2] - prev_d[2]);
    int ncon = 0, x1 = -1;
    for (int x = 0; x < 3; x++) if (c->node_dofs[3 * i + x] < 0) { ncon++; x1 = x; }
    if (ncon == 2) s0 = s1 = 0;
    if (ncon == 1) { /* slip across the constrained direction is not slip of the model */
      double ct = c->frames[9 * i + 3 + x1], co = c->frames[9 * i + 6 + x1], nn = hypot(ct, co), e0 = -co / nn, e1 = ct / nn, al = s0 * e0 + s1 * e1;
      s0 = al * e0; s1 = al * e1;
    }
    double sn = hypot(s0, s1);
    memcpy(prev_u[i], un, sizeof un);
    if (adaptive) continue;
    if (sn > tol_u && pn > tol_f) {
      double dev = hypot(pt0 - cone * s0 / sn, pt1 - cone * s1 / sn);
      if (dev > tol_f + cone * 1e-9 * SCALE_U / sn) { snprintf(msg, sizeof msg, "node %d slips %g m but P_T is %g N off mu P_n along it", i, sn, dev); return msg; }
    }
    if (ptn < cone - tol_f && sn > tol_u) { snprintf(msg, sizeof msg, "node %d slips %g m inside the cone", i, sn); return msg; }
    double archard = c->wear / c->weights[i] * (pn > 0 ? pn : 0) * sn, dw = wear[i] - prev_w[i];
    if (wear[i] < 0 || fabs(dw - archard) > 1e-6 * archard + 1e-3 * tol_u) { snprintf(msg, sizeof msg, "node %d: wear increment %g, Archard %g", i, dw, archard); return msg; }
  }
  return NULL;
}

/* Runs a case; returns 0 when every promise holds. counts[0] += accepted increments,
 * counts[1] += clean failures, counts[2] += refused models. */
static int run_case(const Case *c, uint64_t seed, long *counts) {
  FrettingSolver *h = NULL;
  FrettingStatus s = create(c, &h);
  char m[512];
  if (s != FRETTING_STATUS_OK) {
    fretting_last_error_message(m, sizeof m);
    char key[256], want[32];
    fretting_last_error_key(key, sizeof key);
    snprintf(want, sizeof want, "frames[%d]", c->must_refuse);
    if (c->must_refuse >= 0 && strcmp(key, want) == 0) { counts[2]++; return 0; }
    fprintf(stderr, "seed %llu: model refused (%d): %s\n", (unsigned long long)seed, (int)s, m);
    return 1;
  }
  if (c->must_refuse >= 0) {
    fprintf(stderr, "seed %llu: node %d has a constrained component along its normal but was accepted\n", (unsigned long long)seed, c->must_refuse);
    fretting_free(h);
    return 1;
  }
  double kmax = 0, prev_u[MAX_NODES][3] = {{0}}, prev_d[3] = {0, 0, 0}, prev_w[MAX_NODES];
  for (int a = 0; a < c->n_dofs; a++) if (c->k[a * c->n_dofs + a] > kmax) kmax = c->k[a * c->n_dofs + a];
  size_t size = 0;
  fretting_checkpoint_size(h, &size);
  unsigned char *before = malloc(size), *after = malloc(size);
  int bad = 0;
  for (int k = 0; k < c->steps && !bad; k++) {
    double wear[MAX_NODES];
    fretting_get_state(h, c->nc, NULL, NULL, NULL, wear, NULL);
    memcpy(prev_w, wear, sizeof wear);
    fretting_checkpoint_save(h, before, size);
    fretting_set_foundation(h, c->path[k][0], c->path[k][1], c->path[k][2]);
    s = fretting_step(h, 1.0, NULL, 0);
    if (s == FRETTING_STATUS_OK) {
      counts[0]++;
      const char *v = check(c, h, k, prev_u, prev_d, prev_w, kmax);
      if (v) { fprintf(stderr, "seed %llu increment %d: %s\n", (unsigned long long)seed, k, v); bad = 1; }
      memcpy(prev_d, c->path[k], sizeof prev_d);
    } else {
      counts[1]++;
      fretting_checkpoint_save(h, after, size);
      /* The image ends with the drive set for the next step (per direction its kind and
       * value: 6 reals) and the 8-byte checksum: compare the state part before them. */
      if (s != FRETTING_STATUS_NOT_CONVERGED || memcmp(before, after, size - 56) != 0) {
        fretting_last_error_message(m, sizeof m);
        fprintf(stderr, "seed %llu increment %d: failed with %d (%s) and changed the state\n", (unsigned long long)seed, k, (int)s, m);
        bad = 1;
      }
      fretting_set_foundation(h, prev_d[0], prev_d[1], prev_d[2]);
    }
  }
  free(before); free(after);
  fretting_free(h);
  return bad;
}

/* The case: two coupled nodes, frames rotated about the global axes, node 0
 * with its global x component constrained and x in its tangent plane; then the same
 * node with a normal tilted towards x, which must be refused. */
static int defect_case(long *counts) {
  Case c;
  memset(&c, 0, sizeof c);
  c.nc = 2; c.n_dofs = 7; c.must_refuse = -1; c.steps = 16; c.mu = 0.6; c.wear = 3e-11; c.base = 1; c.upper = 1;
  double n0[3] = {0, 0.6, 0.8}, t0[3] = {0.6, 0.64, -0.48}, n1[3] = {0.48, 0.6, 0.64}, t1[3] = {0.8, 0.0, -0.6};
  double o0[3] = {n0[1] * t0[2] - n0[2] * t0[1], n0[2] * t0[0] - n0[0] * t0[2], n0[0] * t0[1] - n0[1] * t0[0]};
  double o1[3] = {-(n1[1] * t1[2] - n1[2] * t1[1]), -(n1[2] * t1[0] - n1[0] * t1[2]), -(n1[0] * t1[1] - n1[1] * t1[0])}; /* left-handed */
  memcpy(c.frames, n0, 24); memcpy(c.frames + 3, t0, 24); memcpy(c.frames + 6, o0, 24);
  memcpy(c.frames + 9, n1, 24); memcpy(c.frames + 12, t1, 24); memcpy(c.frames + 15, o1, 24);
  int64_t nd[6] = {-1, 0, 1, 2, 3, 4};
  memcpy(c.node_dofs, nd, sizeof nd);
  for (int r = 0; r < 7; r++)
    for (int col = 0; col < 7; col++) c.k[r * 7 + col] = 1e9 * ((r == col) * 3.0 + (r != col) * 0.4 / (1 + abs(r - col)));
  c.gaps[0] = 1e-6; c.gaps[1] = 3e-6; c.weights[0] = 1e-4; c.weights[1] = 2e-4;
  double d_n[16] = {2, 4, 6, 8, 9, 9, 9, 9, 9, 9, 9, 9, 7, 9, 9, 9}, d_t[16] = {0, 0, 0, 0, 2, 4, 6, 4, 2, 0, -2, -4, -2, 0, 3, 6};
  for (int k = 0; k < 16; k++) { c.path[k][0] = 1e-6 * d_n[k]; c.path[k][1] = 1e-6 * d_t[k]; c.path[k][2] = 0.5e-6 * d_t[k]; }
  int bad = run_case(&c, 0, counts);
  CHECK(counts[0] == 16, "the defect case accepted %ld of 16 increments", counts[0]);
  /* Tilt node 0's normal towards the constrained x: refused, naming the node. */
  double n0b[3] = {0.1, 0.6, 0.0}, t0b[3] = {0.6, -0.1, 0.0};
  n0b[2] = sqrt(1 - 0.37); normalise(n0b); orthogonalise(t0b, n0b);
  double o0b[3] = {n0b[1] * t0b[2] - n0b[2] * t0b[1], n0b[2] * t0b[0] - n0b[0] * t0b[2], n0b[0] * t0b[1] - n0b[1] * t0b[0]};
  memcpy(c.frames, n0b, 24); memcpy(c.frames + 3, t0b, 24); memcpy(c.frames + 6, o0b, 24);
  FrettingSolver *h = (FrettingSolver *)1;
  expect_error(create(&c, &h), FRETTING_STATUS_INVALID_ARGUMENT, "frames[0]", "constrained component along the normal");
  CHECK(h == NULL, "out is cleared");
  return bad;
}

/* One argument of a valid model corrupted: never OK, always a message, never a crash. */
static int malformed(const Case *c0, uint64_t seed) {
  Case c = *c0;
  int64_t rp[MAX_DOFS + 1], ci[MAX_DOFS * MAX_DOFS], nd[3 * MAX_NODES];
  double v[MAX_DOFS * MAX_DOFS];
  int64_t nnz = csr(&c, rp, ci, v);
  for (int i = 0; i < 3 * c.nc; i++) nd[i] = c.node_dofs[i] < 0 ? c.base - 1 : c.node_dofs[i] + c.base;
  int64_t n = c.n_dofs, nc = c.nc;
  double mu = c.mu, wear = c.wear, fr[9 * MAX_NODES], g[MAX_NODES], w[MAX_NODES];
  memcpy(fr, c.frames, sizeof fr); memcpy(g, c.gaps, sizeof g); memcpy(w, c.weights, sizeof w);
  int base = c.base, what = below(14), e = below((int)nnz), i = below(c.nc);
  FrettingStatus want = FRETTING_STATUS_INVALID_ARGUMENT;
  switch (what) {
    case 0: v[e] = NAN; want = FRETTING_STATUS_NON_FINITE; break;
    case 1: mu = unit() < 0.5 ? NAN : INFINITY; want = FRETTING_STATUS_NON_FINITE; break;
    case 2: wear = -1e-12; break;
    case 3: mu = -0.1; break;
    case 4: ci[e] = n + base + below(3); break;                 /* column out of range */
    case 5: base = 1 - base; break;                            /* index base mixed up */
    case 6: fr[9 * i + 3 * below(3) + below(3)] += 0.2; break; /* frame not orthonormal */
    case 7: w[i] = unit() < 0.5 ? 0.0 : -1e-4; break;
    case 8: g[i] = NAN; want = FRETTING_STATUS_NON_FINITE; break;
    case 9: nc = (int64_t)1 << 40; break;                      /* absurd sizes */
    case 10: n = (int64_t)1 << 40; break;
    case 11: { /* a DOF given twice */
      int a = below(3 * c.nc), b = below(3 * c.nc);
      if (a == b || nd[a] < base) { want = FRETTING_STATUS_OK; break; }
      nd[b] = nd[a];
      break;
    }
    case 12: /* an asymmetric "full" matrix */
      if (c.upper || c.n_dofs < 2) { want = FRETTING_STATUS_OK; break; }
      v[1] *= 1.01;
      break;
    default: rp[0] = base + 1; break;
  }
  if (want == FRETTING_STATUS_OK) return 0;
  FrettingSolver *h = NULL;
  FrettingStatus s = fretting_create(n, rp, ci, v, c.upper, base, nc, nd, fr, g, w, mu, wear, NULL, &h);
  char m[512];
  size_t len = fretting_last_error_message(m, sizeof m);
  if (s == FRETTING_STATUS_OK || h != NULL || len == 0) {
    fprintf(stderr, "seed %llu: corruption %d was not refused (status %d)\n", (unsigned long long)seed, what, (int)s);
    fretting_free(h);
    return 1;
  }
  if (s != want) {
    fprintf(stderr, "seed %llu: corruption %d gave status %d, want %d: %s\n", (unsigned long long)seed, what, (int)s, (int)want, m);
    return 1;
  }
  return 0;
}

int main(int argc, char **argv) {
  int cases = argc > 1 ? atoi(argv[1]) : 2000;
  uint64_t seed = argc > 2 ? strtoull(argv[2], NULL, 10) : 20261214ULL;
  long counts[3] = {0, 0, 0}, defect[3] = {0, 0, 0};
  int broken = defect_case(defect);
  for (int k = 0; k < cases; k++) {
    uint64_t s = cases == 1 ? seed : (seed + (uint64_t)k) * 0x9E3779B97F4A7C15ULL | 1;
    rng_state = s;
    Case c;
    random_case(&c);
    broken += run_case(&c, s, counts);
    if (c.must_refuse < 0) broken += malformed(&c, s);
  }
  /* A quarter of the models again with the default options: sub-divided steps keep the
   * state's contact conditions and leave the state untouched when they fail. */
  long sub[3] = {0, 0, 0};
  adaptive = 1;
  for (int k = 0; k < (cases + 3) / 4; k++) {
    uint64_t s = cases == 1 ? seed : (seed + (uint64_t)k) * 0x9E3779B97F4A7C15ULL | 1;
    rng_state = s;
    Case c;
    random_case(&c);
    broken += run_case(&c, s, sub);
  }
  printf("properties.c: defect case %ld increments; %d random models, %ld accepted increments checked, %ld failed cleanly, %ld refused models; "
         "sub-divided steps: %d models, %ld accepted steps checked, %ld failed cleanly; %d broken\n",
         defect[0], cases, counts[0], counts[1], counts[2], (cases + 3) / 4, sub[0], sub[1], broken + failures);
  return broken + failures != 0;
}
