/* A CalculiX model driven through the fretting C ABI, as a legacy FE code's user does it.
 *
 *   ccx_fretting JOB [options]
 *
 * JOB is a CalculiX job (JOB.inp, and JOB.sti, JOB.dof written by CalculiX's
 * *FREQUENCY, SOLVER=MATRIXSTORAGE step). The program reads
 * - from JOB.inp: *NODE, *ELEMENT (C3D8), the node set NCONTACT (the contact nodes) and
 *   the element set ECONTACT (elements whose face S2, nodes 5-8, is the contact surface);
 * - from JOB.dof: equation i is `node.direction` (constrained DOFs are left out);
 * - from JOB.sti: K as 1-based `row col value`, the upper triangle sorted by column;
 * builds K in CSR (upper triangle), the contact nodes' DOFs (a constrained direction is
 * -1), their weights I_i and frames from the facets (`fretting_surface_facets`, symmetry
 * planes x = 0 and y = 0), the gaps of the paper's punch 1 (g = c (x^2 + y^2), c = 5e-3 1/m,
 * a sphere of radius 100 m), creates the solver and runs a fretting program: indentation
 * to `--depth` in 5 increments, then `--cycles` tangential cycles of amplitude `--slide`
 * (8 increments each), mu = 0.3, k = 1e-8 1/Pa.
 *
 * Options:
 *   --builtin P O D  step the library's own FE body (the punch mesh {1, P, O, D}) with the
 *                    same program and require the forces to agree to 1e-9 relative
 *   --hertz TOL      require the normal force after the indentation within TOL (relative)
 *                    of Hertz's 4/3 E* sqrt(R) d^1.5
 *   --worn CCX       write JOB_worn.inp (the contact nodes moved by their wear gap along
 *                    -n, our contact forces as *CLOAD, a *STATIC step), run CCX on it and
 *                    compare CalculiX's contact-node displacements with ours
 *   --condensed      export W (fretting_get_compliance), turn it into the compliance on
 *                    the contact nodes' global components (a host's superelement) and
 *                    create a second solver from it (fretting_create_condensed), with a
 *                    tangential load pattern given as its contact displacements; both
 *                    run indentation then the load pattern cycled, forces to 1e-9
 *   --bench N        time N creations from CalculiX's K (ordering + factorisation + W)
 * Exit status 0 when every requested check holds. SI units throughout. */
#define _POSIX_C_SOURCE 200809L
#include "fretting.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <ctype.h>

#define PI 3.14159265358979323846
#define MU 0.3
#define WEAR 1e-8
#define PUNCH_C 5e-3
#define RAMP 5
#define PER_CYCLE 8

static void die(const char *what) {
  fprintf(stderr, "ccx_fretting: %s\n", what);
  exit(2);
}

static void check(FrettingStatus s, const char *call) {
  if (s != FRETTING_STATUS_OK) {
    char msg[1024];
    fretting_last_error_message(msg, sizeof msg);
    fprintf(stderr, "ccx_fretting: %s failed (status %d): %s\n", call, (int)s, msg);
    exit(1);
  }
}

static void *grow(void *p, size_t n, size_t size) {
  void *q = realloc(p, n * size);
  if (!q) die("out of memory");
  return q;
}

/* ---- the deck ---------------------------------------------------------------- */
typedef struct {
  long max_node;
  double *xyz;  /* [max_node + 1][3], by CalculiX node id */
  long n_elems, max_elem;
  long *elem;   /* [max_elem + 1][8] */
  long n_contact, *contact;  /* NCONTACT, in the deck's order */
  long n_top, *top;          /* ECONTACT */
} Deck;

static int keyword(const char *line, const char *key) {
  size_t n = strlen(key);
  for (size_t i = 0; i < n; i++)
    if (toupper((unsigned char)line[i]) != key[i]) return 0;
  return 1;
}

/* *NODE itself, not *NODE PRINT or *NODE FILE. */
static int node_block(const char *line) {
  return keyword(line, "*NODE") && (line[5] == ',' || line[5] == '\n' || line[5] == '\r');
}

static int has_param(const char *line, const char *param) {
  char up[512];
  size_t i = 0, j = 0;
  for (; line[i] && j + 1 < sizeof up; i++)
    if (line[i] != ' ') up[j++] = (char)toupper((unsigned char)line[i]);
  up[j] = 0;
  return strstr(up, param) != NULL;
}

/* Appends the integers of a data line to *list. */
static void ids_of(const char *line, long **list, long *n, long *cap) {
  const char *p = line;
  char *end;
  for (;;) {
    while (*p == ' ' || *p == ',' || *p == '\t') p++;
    if (!*p || *p == '\n' || *p == '\r') break;
    long v = strtol(p, &end, 10);
    if (end == p) die("a set line holds something that is not a node or element number");
    if (*n == *cap) { *cap = *cap ? 2 * *cap : 256; *list = grow(*list, (size_t)*cap, sizeof **list); }
    (*list)[(*n)++] = v;
    p = end;
  }
}

static Deck read_deck(const char *path) {
  FILE *f = fopen(path, "r");
  if (!f) { perror(path); exit(2); }
  Deck d;
  memset(&d, 0, sizeof d);
  long cap_node = 0, cap_c = 0, cap_t = 0;
  char line[1024];
  enum { NONE, NODES, ELEMS, NCONTACT, ECONTACT } mode = NONE;
  while (fgets(line, sizeof line, f)) {
    if (line[0] == '*') {
      if (line[1] == '*') continue; /* comment */
      mode = NONE;
      if (node_block(line)) mode = NODES;
      else if (keyword(line, "*ELEMENT")) {
        if (!has_param(line, "TYPE=C3D8") || has_param(line, "TYPE=C3D8R") || has_param(line, "TYPE=C3D8I")) die("only *ELEMENT, TYPE=C3D8 is read");
        mode = ELEMS;
      } else if (keyword(line, "*NSET") && has_param(line, "NSET=NCONTACT")) mode = NCONTACT;
      else if (keyword(line, "*ELSET") && has_param(line, "ELSET=ECONTACT")) mode = ECONTACT;
      continue;
    }
    if (mode == NODES) {
      long id;
      double x, y, z;
      if (sscanf(line, "%ld , %lf , %lf , %lf", &id, &x, &y, &z) != 4 || id < 1) die("a *NODE line is not `id, x, y, z`");
      if (id >= cap_node) {
        long c = cap_node ? cap_node : 1024;
        while (c <= id) c *= 2;
        d.xyz = grow(d.xyz, (size_t)(3 * c), sizeof *d.xyz);
        for (long i = 3 * cap_node; i < 3 * c; i++) d.xyz[i] = NAN;
        cap_node = c;
      }
      d.xyz[3 * id] = x; d.xyz[3 * id + 1] = y; d.xyz[3 * id + 2] = z;
      if (id > d.max_node) d.max_node = id;
    } else if (mode == ELEMS) {
      long v[9];
      if (sscanf(line, "%ld , %ld , %ld , %ld , %ld , %ld , %ld , %ld , %ld", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &v[7], &v[8]) != 9)
        die("a C3D8 *ELEMENT line is not `id, n1, ..., n8` on one line");
      if (v[0] > d.max_elem) {
        long c = d.max_elem ? d.max_elem : 1024;
        while (c <= v[0]) c *= 2;
        d.elem = grow(d.elem, (size_t)(8 * (c + 1)), sizeof *d.elem);
        for (long i = 8 * (d.max_elem + 1); i < 8 * (c + 1); i++) d.elem[i] = 0;
        d.max_elem = c;
      }
      memcpy(&d.elem[8 * v[0]], &v[1], 8 * sizeof(long));
      d.n_elems++;
    } else if (mode == NCONTACT) {
      ids_of(line, &d.contact, &d.n_contact, &cap_c);
    } else if (mode == ECONTACT) {
      ids_of(line, &d.top, &d.n_top, &cap_t);
    }
  }
  fclose(f);
  if (!d.n_contact || !d.n_top) die("the deck needs the node set NCONTACT and the element set ECONTACT");
  for (long i = 0; i < d.n_contact; i++)
    if (d.contact[i] > d.max_node || isnan(d.xyz[3 * d.contact[i]])) die("NCONTACT names a node the deck does not define");
  return d;
}

/* ---- CalculiX's K --------------------------------------------------------------- */
typedef struct {
  long n;            /* equations */
  long *node, *dir;  /* of each equation (dir 0..2) */
  int64_t *row_ptr, *col_idx;
  double *values;
} Stiffness;

static Stiffness read_stiffness(const char *job) {
  Stiffness k;
  memset(&k, 0, sizeof k);
  char path[1024];
  snprintf(path, sizeof path, "%s.dof", job);
  FILE *f = fopen(path, "r");
  if (!f) { perror(path); exit(2); }
  long cap = 0, node, dir;
  char line[256];
  while (fgets(line, sizeof line, f)) {
    if (sscanf(line, "%ld.%ld", &node, &dir) != 2 || dir < 1 || dir > 3) die("a .dof line is not `node.direction`");
    if (k.n == cap) { cap = cap ? 2 * cap : 4096; k.node = grow(k.node, (size_t)cap, sizeof *k.node); k.dir = grow(k.dir, (size_t)cap, sizeof *k.dir); }
    k.node[k.n] = node; k.dir[k.n] = dir - 1; k.n++;
  }
  fclose(f);
  snprintf(path, sizeof path, "%s.sti", job);
  f = fopen(path, "r");
  if (!f) { perror(path); exit(2); }
  long nnz = 0, capv = 0, *ri = NULL, *ci = NULL;
  double *v = NULL;
  long i, j;
  double x;
  while (fscanf(f, "%ld %ld %lf", &i, &j, &x) == 3) {
    if (i < 1 || j < i || j > k.n) die(".sti entry outside the upper triangle of K");
    if (nnz == capv) { capv = capv ? 2 * capv : 65536; ri = grow(ri, (size_t)capv, sizeof *ri); ci = grow(ci, (size_t)capv, sizeof *ci); v = grow(v, (size_t)capv, sizeof *v); }
    ri[nnz] = i - 1; ci[nnz] = j - 1; v[nnz] = x; nnz++;
  }
  fclose(f);
  /* Upper triangle by columns = its transpose's rows: count, then place (columns stay sorted). */
  k.row_ptr = calloc((size_t)k.n + 1, sizeof *k.row_ptr);
  k.col_idx = malloc((size_t)nnz * sizeof *k.col_idx);
  k.values = malloc((size_t)nnz * sizeof *k.values);
  if (!k.row_ptr || !k.col_idx || !k.values) die("out of memory");
  for (long e = 0; e < nnz; e++) k.row_ptr[ri[e] + 1]++;
  for (long r = 0; r < k.n; r++) k.row_ptr[r + 1] += k.row_ptr[r];
  int64_t *next = malloc((size_t)k.n * sizeof *next);
  if (!next) die("out of memory");
  memcpy(next, k.row_ptr, (size_t)k.n * sizeof *next);
  for (long e = 0; e < nnz; e++) { int64_t p = next[ri[e]]++; k.col_idx[p] = ci[e]; k.values[p] = v[e]; }
  free(next); free(ri); free(ci); free(v);
  return k;
}

/* ---- the contact surface ------------------------------------------------------- */
typedef struct {
  int64_t nc;
  long *node;          /* CalculiX node of each contact node */
  double *xyz, *weights, *frames, *gaps;
  int64_t *node_dofs;  /* 0-based equations, -1 constrained */
  int32_t *edge;
} Surface;

static Surface surface_of(const Deck *d, const Stiffness *k) {
  Surface s;
  s.nc = d->n_contact;
  long *index = malloc((size_t)(d->max_node + 1) * sizeof *index);
  s.node = malloc((size_t)s.nc * sizeof *s.node);
  s.xyz = malloc((size_t)s.nc * 3 * sizeof *s.xyz);
  s.weights = malloc((size_t)s.nc * sizeof *s.weights);
  s.frames = malloc((size_t)s.nc * 9 * sizeof *s.frames);
  s.gaps = malloc((size_t)s.nc * sizeof *s.gaps);
  s.node_dofs = malloc((size_t)s.nc * 3 * sizeof *s.node_dofs);
  s.edge = calloc((size_t)s.nc, sizeof *s.edge);
  int64_t *facets = malloc((size_t)d->n_top * 4 * sizeof *facets);
  if (!index || !s.node || !s.xyz || !s.weights || !s.frames || !s.gaps || !s.node_dofs || !s.edge || !facets) die("out of memory");
  for (long i = 0; i <= d->max_node; i++) index[i] = -1;
  for (int64_t c = 0; c < s.nc; c++) {
    long id = d->contact[c];
    s.node[c] = id;
    index[id] = (long)c;
    memcpy(&s.xyz[3 * c], &d->xyz[3 * id], 3 * sizeof(double));
    s.gaps[c] = PUNCH_C * (s.xyz[3 * c] * s.xyz[3 * c] + s.xyz[3 * c + 1] * s.xyz[3 * c + 1]);
    for (int x = 0; x < 3; x++) s.node_dofs[3 * c + x] = -1;
  }
  for (long e = 0; e < k->n; e++)
    if (k->node[e] <= d->max_node && index[k->node[e]] >= 0) s.node_dofs[3 * index[k->node[e]] + k->dir[e]] = e;
  /* Face S2 of a C3D8: nodes 5-8, counter-clockwise seen from outside. */
  for (long f = 0; f < d->n_top; f++) {
    long e = d->top[f];
    if (e < 1 || e > d->max_elem || d->elem[8 * e] == 0) die("ECONTACT names an element the deck does not define");
    for (int a = 0; a < 4; a++) {
      long c = index[d->elem[8 * e + 4 + a]];
      if (c < 0) die("a face S2 node of ECONTACT is not in NCONTACT");
      facets[4 * f + a] = c;
    }
  }
  const double planes[2][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}};
  check(fretting_surface_facets(s.nc, s.xyz, d->n_top, facets, 0, 2, &planes[0][0], NULL, s.weights, s.frames), "fretting_surface_facets");
  /* The patch's edge: sides of one facet only, unless they lie in a symmetry plane. */
  for (long f = 0; f < d->n_top; f++)
    for (int a = 0; a < 4; a++) {
      int64_t p = facets[4 * f + a], q = facets[4 * f + (a + 1) % 4];
      int shared = 0;
      for (long g = 0; g < d->n_top && !shared; g++)
        for (int b = 0; b < 4 && g != f; b++)
          if (facets[4 * g + b] == q && facets[4 * g + (b + 1) % 4] == p) shared = 1;
      int in_plane = (s.xyz[3 * p] == 0 && s.xyz[3 * q] == 0) || (s.xyz[3 * p + 1] == 0 && s.xyz[3 * q + 1] == 0);
      if (!shared && !in_plane) s.edge[p] = s.edge[q] = 1;
    }
  free(facets);
  free(index);
  return s;
}

/* The program's foundation position at increment i (from 1). */
static void foundation(int i, double depth, double slide, double *d_n, double *d_t) {
  if (i <= RAMP) { *d_n = depth * i / RAMP; *d_t = 0; return; }
  int k = (i - RAMP) % PER_CYCLE; /* 0 .. 7 in a cycle: 0, A, 0, -A, 0 */
  *d_n = depth;
  *d_t = slide * sin(2 * PI * k / PER_CYCLE);
}

static double seconds(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* `positions`: each equation's node position for a nested dissection, or NULL (AMD). */
static FrettingSolver *create(const Stiffness *k, const Surface *s, const double *positions) {
  FrettingOptions o;
  check(fretting_options_default(&o), "fretting_options_default");
  o.dof_positions = positions;
  FrettingSolver *h = NULL;
  check(fretting_create(k->n, k->row_ptr, k->col_idx, k->values, 1, 0, s->nc, s->node_dofs, s->frames, s->gaps, s->weights, MU, WEAR, &o, &h), "fretting_create");
  check(fretting_set_patch_edge(h, s->edge, s->nc), "fretting_set_patch_edge");
  return h;
}

/* A host that condensed its body: the library's W of CalculiX's K in global components
 * (the compliance a superelement would give) into fretting_create_condensed, and a load
 * pattern (1 kN along x on every contact node, cycled) given by its contact displacements.
 * Returns 1 when the two solvers' forces differ by more than 1e-9 of the largest. */
static int condensed_check(const Stiffness *k, const Surface *s, const double *positions) {
  int64_t nc = s->nc, m = 0;
  FrettingSolver *a = create(k, s, positions), *b = NULL;
  double *w = malloc((size_t)(9 * nc * nc) * sizeof *w), *fr = malloc((size_t)(9 * nc) * sizeof *fr);
  int64_t *row = malloc((size_t)(3 * nc) * sizeof *row);
  if (!w || !fr || !row) die("out of memory");
  check(fretting_get_compliance(a, nc, w, fr), "fretting_get_compliance");
  for (int64_t i = 0; i < 3 * nc; i++) row[i] = s->node_dofs[i] >= 0 ? m++ : -1;
  /* Global compliance of the retained rows: F_i^T W_ij F_j, block by block. */
  double *wg = calloc((size_t)(m * m), sizeof *wg), *f = calloc((size_t)k->n, sizeof *f), *u = malloc((size_t)k->n * sizeof *u);
  double *up = malloc((size_t)m * sizeof *up);
  if (!wg || !f || !u || !up) die("out of memory");
  for (int64_t i = 0; i < nc; i++)
    for (int64_t j = 0; j < nc; j++)
      for (int x = 0; x < 3; x++)
        for (int y = 0; y < 3; y++) {
          if (row[3 * i + x] < 0 || row[3 * j + y] < 0) continue;
          double v = 0;
          for (int p = 0; p < 3; p++)
            for (int q = 0; q < 3; q++) v += fr[9 * i + 3 * p + x] * w[(3 * i + p) * 3 * nc + 3 * j + q] * fr[9 * j + 3 * q + y];
          wg[row[3 * i + x] * m + row[3 * j + y]] = v;
        }
  double q = 0;
  for (int64_t i = 0; i < nc; i++)
    if (s->node_dofs[3 * i] >= 0) { f[s->node_dofs[3 * i]] = 1e3; q += 1e3; }
  check(fretting_get_displacement(a, f, u, k->n), "fretting_get_displacement");
  for (int64_t r = 0; r < 3 * nc; r++)
    if (row[r] >= 0) up[row[r]] = u[s->node_dofs[r]];
  FrettingOptions o;
  check(fretting_options_default(&o), "fretting_options_default");
  check(fretting_create_condensed(m, wg, 1, 0, nc, row, fr, s->gaps, s->weights, MU, WEAR, 1, up, &o, &b), "fretting_create_condensed");
  check(fretting_set_patch_edge(b, s->edge, nc), "fretting_set_patch_edge");
  double *p = malloc((size_t)(3 * nc) * sizeof *p), *pb = malloc((size_t)(3 * nc) * sizeof *pb), *fa = malloc((size_t)k->n * sizeof *fa);
  if (!p || !pb || !fa) die("out of memory");
  double worst = 0;
  int n_inc = RAMP + PER_CYCLE;
  FrettingInfo in;
  for (int i = 1; i <= n_inc; i++) {
    double d_n = 7e-5 * (i < RAMP ? i : RAMP) / RAMP;
    double amp = i <= RAMP ? 0 : sin(2 * PI * (i - RAMP) / PER_CYCLE);
    for (long e = 0; e < k->n; e++) fa[e] = amp * f[e];
    check(fretting_set_foundation(a, d_n, 0, 0), "fretting_set_foundation");
    check(fretting_step(a, 1.0, fa, k->n), "fretting_step");
    check(fretting_set_foundation(b, d_n, 0, 0), "fretting_set_foundation");
    check(fretting_step_loads(b, 1.0, &amp, 1), "fretting_step_loads (condensed)");
    check(fretting_get_state(a, nc, p, NULL, NULL, NULL, NULL), "fretting_get_state");
    check(fretting_get_state(b, nc, pb, NULL, NULL, NULL, NULL), "fretting_get_state");
    double big = 0, diff = 0;
    for (int64_t c = 0; c < 3 * nc; c++) { big = fmax(big, fabs(p[c])); diff = fmax(diff, fabs(p[c] - pb[c])); }
    worst = fmax(worst, diff / big);
  }
  check(fretting_get_info(b, &in), "fretting_get_info");
  printf("condensed host (%lld retained rows, compliance from fretting_get_compliance; a tangential load pattern of %.3g N along x, given as displacements, cycled once): %lld stick, %lld slip at the end; forces against CalculiX's K: %.2e of the largest (tolerance 1e-9)\n",
         (long long)m, q, (long long)in.n_stick, (long long)in.n_slip, worst);
  fretting_free(a);
  fretting_free(b);
  free(w); free(fr); free(row); free(wg); free(f); free(u); free(up); free(p); free(pb); free(fa);
  if (!(worst <= 1e-9)) { printf("FAILED: the condensed host's solver differs\n"); return 1; }
  return 0;
}

/* Writes JOB_worn.inp: the deck with the contact nodes moved by -w n and a static step
 * loaded by the contact forces -(P_n n + P_t t + P_o o) the foundation exerts.
 * CalculiX reads at most 20 characters a number: 14 significant digits. */
static void write_worn(const char *job, const Surface *s, const double *p, const double *wear, const char *worn) {
  char path[1024];
  snprintf(path, sizeof path, "%s.inp", job);
  FILE *in = fopen(path, "r");
  FILE *out = fopen(worn, "w");
  if (!in || !out) die("cannot open the deck or the worn deck");
  char line[1024];
  int nodes = 0;
  while (fgets(line, sizeof line, in)) {
    if (line[0] == '*' && line[1] != '*') {
      nodes = node_block(line);
      if (keyword(line, "*STEP")) break;
    } else if (nodes) {
      long id;
      if (sscanf(line, "%ld", &id) == 1) {
        for (int64_t c = 0; c < s->nc; c++)
          if (s->node[c] == id) {
            const double *n = &s->frames[9 * c];
            fprintf(out, "%ld, %.14g, %.14g, %.14g\n", id, s->xyz[3 * c] - wear[c] * n[0], s->xyz[3 * c + 1] - wear[c] * n[1], s->xyz[3 * c + 2] - wear[c] * n[2]);
            goto next;
          }
      }
    }
    fputs(line, out);
  next:;
  }
  fprintf(out, "** The contact forces of the fretting run, on the worn surface (N).\n*STEP\n*STATIC\n*CLOAD\n");
  for (int64_t c = 0; c < s->nc; c++)
    for (int x = 0; x < 3; x++) {
      const double *f = &s->frames[9 * c];
      double g = -(p[3 * c] * f[x] + p[3 * c + 1] * f[3 + x] + p[3 * c + 2] * f[6 + x]);
      if (g != 0 && s->node_dofs[3 * c + x] >= 0) fprintf(out, "%ld, %d, %.13e\n", s->node[c], x + 1, g);
    }
  fprintf(out, "*NODE PRINT, NSET=NCONTACT\nU\n*NODE FILE\nU\n*EL FILE\nS\n*END STEP\n");
  fclose(in);
  fclose(out);
}

/* Reads the contact nodes' displacements of CalculiX's .dat into u[nc][3]. */
static void read_dat(const char *path, const Surface *s, double *u) {
  FILE *f = fopen(path, "r");
  if (!f) { perror(path); exit(1); }
  char line[1024];
  int in = 0;
  long found = 0;
  for (int64_t i = 0; i < 3 * s->nc; i++) u[i] = NAN;
  while (fgets(line, sizeof line, f)) {
    if (strstr(line, "displacements")) { in = 1; continue; }
    long id;
    double v[3];
    if (in && sscanf(line, "%ld %lf %lf %lf", &id, &v[0], &v[1], &v[2]) == 4)
      for (int64_t c = 0; c < s->nc; c++)
        if (s->node[c] == id) { memcpy(&u[3 * c], v, sizeof v); found++; }
  }
  fclose(f);
  if (found != s->nc) die("the .dat file lacks displacements of some contact nodes");
}

int main(int argc, char **argv) {
  if (argc < 2) die("usage: ccx_fretting JOB [--builtin P O D] [--hertz TOL] [--worn CCX] [--bench N] [--depth D] [--slide A] [--cycles N]");
  const char *job = argv[1], *ccx = NULL;
  int builtin = 0, bench = 0, cycles = 2, condensed = 0;
  FrettingPunchMesh mesh = {1.0, 10, 6, 12};
  double hertz_tol = -1, depth = 7e-5, slide = 2e-6;
  for (int a = 2; a < argc; a++) {
    if (!strcmp(argv[a], "--builtin") && a + 3 < argc) { builtin = 1; mesh.patch = atoi(argv[a + 1]); mesh.outer = atoi(argv[a + 2]); mesh.depth = atoi(argv[a + 3]); a += 3; }
    else if (!strcmp(argv[a], "--hertz") && a + 1 < argc) hertz_tol = atof(argv[++a]);
    else if (!strcmp(argv[a], "--worn") && a + 1 < argc) ccx = argv[++a];
    else if (!strcmp(argv[a], "--bench") && a + 1 < argc) bench = atoi(argv[++a]);
    else if (!strcmp(argv[a], "--condensed")) condensed = 1;
    else if (!strcmp(argv[a], "--depth") && a + 1 < argc) depth = atof(argv[++a]);
    else if (!strcmp(argv[a], "--slide") && a + 1 < argc) slide = atof(argv[++a]);
    else if (!strcmp(argv[a], "--cycles") && a + 1 < argc) cycles = atoi(argv[++a]);
    else { fprintf(stderr, "ccx_fretting: unknown or incomplete option %s\n", argv[a]); return 2; }
  }
  char path[1024];
  snprintf(path, sizeof path, "%s.inp", job);
  Deck deck = read_deck(path);
  Stiffness k = read_stiffness(job);
  Surface s = surface_of(&deck, &k);
  printf("CalculiX model: %ld nodes, %ld C3D8, %ld equations, %lld stored entries of K; %lld contact nodes\n",
         deck.max_node, deck.n_elems, k.n, (long long)k.row_ptr[k.n], (long long)s.nc);
  int failed = 0;

  /* The position of each equation's node: fretting_create orders K by nested dissection. */
  double *positions = malloc((size_t)k.n * 3 * sizeof *positions);
  if (!positions) die("out of memory");
  for (long e = 0; e < k.n; e++) memcpy(&positions[3 * e], &deck.xyz[3 * k.node[e]], 3 * sizeof(double));
  if (bench > 0) {
    double best_amd = 1e30, best_nd = 1e30, best_b = 1e30;
    FrettingInfo ia, ind;
    for (int r = 0; r < bench; r++) {
      double t0 = seconds();
      FrettingSolver *h = create(&k, &s, NULL);
      double t1 = seconds();
      check(fretting_get_info(h, &ia), "fretting_get_info");
      fretting_free(h);
      h = create(&k, &s, positions);
      double t2 = seconds();
      check(fretting_get_info(h, &ind), "fretting_get_info");
      fretting_free(h);
      check(fretting_create_punch(1, &mesh, MU, WEAR, NULL, &h), "fretting_create_punch");
      double t3 = seconds();
      fretting_free(h);
      best_amd = fmin(best_amd, t1 - t0);
      best_nd = fmin(best_nd, t2 - t1);
      best_b = fmin(best_b, t3 - t2);
    }
    printf("fretting_create from CalculiX's K (best of %d): AMD %.3f s (%lld non-zeros of the factor), nested dissection by dof_positions %.3f s (%lld); the built-in body on the same grid (assembly included): %.3f s\n",
           bench, best_amd, (long long)ia.factor_nonzeros, best_nd, (long long)ind.factor_nonzeros, best_b);
    return 0;
  }

  FrettingSolver *h = create(&k, &s, positions), *b = NULL;
  int64_t nc = s.nc;
  double *p = malloc((size_t)nc * 3 * sizeof *p), *pb = malloc((size_t)nc * 3 * sizeof *pb), *wear = malloc((size_t)nc * sizeof *wear);
  if (!p || !pb || !wear) die("out of memory");
  if (builtin) {
    check(fretting_create_punch(1, &mesh, MU, WEAR, NULL, &b), "fretting_create_punch");
    FrettingInfo ib;
    check(fretting_get_info(b, &ib), "fretting_get_info");
    if (ib.n_contact != nc) die("the built-in body has another number of contact nodes");
    /* Same grid, same node order: the facet weights equal the trapezoidal ones. */
    int64_t n_dofs, nnz, n_c;
    check(fretting_export_punch(1, &mesh, &n_dofs, &nnz, &n_c, NULL, NULL, NULL, NULL, NULL, NULL, NULL), "fretting_export_punch");
    int64_t *rp = malloc((size_t)(n_dofs + 1) * sizeof *rp), *ci = malloc((size_t)nnz * sizeof *ci), *nd = malloc((size_t)n_c * 3 * sizeof *nd);
    double *kv = malloc((size_t)nnz * sizeof *kv), *fr = malloc((size_t)n_c * 9 * sizeof *fr), *g = malloc((size_t)n_c * sizeof *g), *w = malloc((size_t)n_c * sizeof *w);
    if (!rp || !ci || !nd || !kv || !fr || !g || !w) die("out of memory");
    check(fretting_export_punch(1, &mesh, &n_dofs, &nnz, &n_c, rp, ci, kv, nd, fr, g, w), "fretting_export_punch");
    double dw = 0, dg = 0, df = 0;
    for (int64_t c = 0; c < nc; c++) {
      dw = fmax(dw, fabs(w[c] - s.weights[c]) / w[c]);
      dg = fmax(dg, fabs(g[c] - s.gaps[c]));
      for (int x = 0; x < 9; x++) df = fmax(df, fabs(fr[9 * c + x] - s.frames[9 * c + x]));
    }
    printf("facets against the built-in surface: weights %.1e relative, frames %.1e, gaps %.1e m\n", dw, df, dg);
    if (dw > 1e-14 || df > 1e-15 || dg > 1e-18) { printf("FAILED: the CalculiX surface is not the built-in one\n"); failed = 1; }
    free(rp); free(ci); free(nd); free(kv); free(fr); free(g); free(w);
  }
  int n_inc = RAMP + PER_CYCLE * cycles;
  double worst = 0;
  for (int i = 1; i <= n_inc; i++) {
    double d_n, d_t;
    foundation(i, depth, slide, &d_n, &d_t);
    check(fretting_set_foundation(h, d_n, d_t, 0), "fretting_set_foundation");
    check(fretting_step(h, 1.0, NULL, 0), "fretting_step");
    FrettingInfo in;
    check(fretting_get_info(h, &in), "fretting_get_info");
    if (b) {
      check(fretting_set_foundation(b, d_n, d_t, 0), "fretting_set_foundation");
      check(fretting_step(b, 1.0, NULL, 0), "fretting_step (built-in)");
      check(fretting_get_state(h, nc, p, NULL, NULL, NULL, NULL), "fretting_get_state");
      check(fretting_get_state(b, nc, pb, NULL, NULL, NULL, NULL), "fretting_get_state");
      double big = 0, diff = 0;
      for (int64_t c = 0; c < 3 * nc; c++) { big = fmax(big, fabs(pb[c])); diff = fmax(diff, fabs(p[c] - pb[c])); }
      if (big > 0) worst = fmax(worst, diff / big);
    }
    if (i == RAMP || i == n_inc)
      printf("increment %2d: d_n = %.3g m, d_t = %.3g m: force (%.6e, %.6e, %.6e) N, %lld stick, %lld slip, %lld Newton it., worn volume %.3e m^3\n",
             i, d_n, d_t, in.force[0], in.force[1], in.force[2], (long long)in.n_stick, (long long)in.n_slip, (long long)in.iterations, in.worn_volume);
    if (i == RAMP && hertz_tol >= 0) {
      double es = 210e9 / (1 - 0.3 * 0.3), r = 1 / (2 * PUNCH_C);
      double fh = 4.0 / 3.0 * es * sqrt(r) * pow(depth, 1.5) / 4; /* the quarter */
      double e = in.force[0] / fh - 1;
      printf("Hertz: quarter force %.6e N, ours %.6e N: %+.2f %% (tolerance %.1f %%)\n", fh, in.force[0], 100 * e, 100 * hertz_tol);
      if (fabs(e) > hertz_tol) { printf("FAILED: the force is off Hertz\n"); failed = 1; }
    }
  }
  if (b) {
    printf("forces against the built-in FE body on the same grid, %d increments: largest difference %.2e of the largest force (tolerance 1e-9)\n", n_inc, worst);
    if (!(worst <= 1e-9)) { printf("FAILED: CalculiX's K does not give the built-in body's forces\n"); failed = 1; }
    fretting_free(b);
  }
  if (condensed && condensed_check(&k, &s, positions)) failed = 1;
  if (ccx) {
    check(fretting_get_state(h, nc, p, NULL, NULL, wear, NULL), "fretting_get_state");
    double *u = malloc((size_t)k.n * sizeof *u), *uc = malloc((size_t)nc * 3 * sizeof *uc);
    if (!u || !uc) die("out of memory");
    check(fretting_get_displacement(h, NULL, u, k.n), "fretting_get_displacement");
    char worn[1024], cmd[2200];
    snprintf(worn, sizeof worn, "%s_worn.inp", job);
    write_worn(job, &s, p, wear, worn);
    snprintf(cmd, sizeof cmd, "%s %s_worn > %s_worn.log 2>&1", ccx, job, job);
    if (system(cmd) != 0) { printf("FAILED: %s\n", cmd); return 1; }
    snprintf(path, sizeof path, "%s_worn.dat", job);
    read_dat(path, &s, uc);
    double big = 0, diff = 0, wmax = 0;
    for (int64_t c = 0; c < nc; c++) {
      wmax = fmax(wmax, wear[c]);
      for (int x = 0; x < 3; x++) {
        double ours = s.node_dofs[3 * c + x] >= 0 ? u[s.node_dofs[3 * c + x]] : 0;
        big = fmax(big, fabs(ours));
        diff = fmax(diff, fabs(ours - uc[3 * c + x]));
      }
    }
    /* Our solver keeps K of the unworn body (wear enters as a gap, eq. 2); CalculiX's
     * worn geometry changes K by O(w / h), w the largest wear gap, h the element size. */
    double h_el = 0.1 / mesh.patch, tol = 1e-10 + wmax / h_el;
    printf("CalculiX on the worn geometry under our contact forces: contact displacements differ by %.2e of the largest (max wear %.2e m; tolerance 1e-10 + w/h = %.1e)\n", diff / big, wmax, tol);
    if (!(diff / big <= tol)) { printf("FAILED: CalculiX's displacements on the worn surface are not ours\n"); failed = 1; }
    /* Our pressure closes CalculiX's gap g0 + w - n.u - d_n where we found contact and
     * leaves it open elsewhere. */
    double closed = 0, open = 1e30;
    for (int64_t c = 0; c < nc; c++) {
      const double *n = &s.frames[9 * c];
      double g = s.gaps[c] + wear[c] - (n[0] * uc[3 * c] + n[1] * uc[3 * c + 1] + n[2] * uc[3 * c + 2]) - depth;
      if (p[3 * c] > 0) closed = fmax(closed, fabs(g));
      else open = fmin(open, g);
    }
    printf("CalculiX's gap under our forces: largest |gap| at our contact nodes %.2e m, smallest gap elsewhere %.2e m (indentation %.1e m; tolerance %.1e m)\n", closed, open, depth, tol * big);
    if (!(closed <= tol * big && open >= -tol * big)) { printf("FAILED: our forces do not make CalculiX's worn body touch where we found contact\n"); failed = 1; }
    free(u); free(uc);
  }
  fretting_free(h);
  free(p); free(pb); free(wear);
  free(positions);
  free(s.node); free(s.xyz); free(s.weights); free(s.frames); free(s.gaps); free(s.node_dofs); free(s.edge);
  free(k.node); free(k.dir); free(k.row_ptr); free(k.col_idx); free(k.values);
  free(deck.xyz); free(deck.elem); free(deck.contact); free(deck.top);
  printf(failed ? "ccx_fretting: FAILED\n" : "ccx_fretting: every check holds\n");
  return failed;
}
