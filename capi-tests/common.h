/* Helpers shared by the C test programs. */
#ifndef CAPI_COMMON_H
#define CAPI_COMMON_H
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fretting.h"

static int failures = 0;
static inline void touch_failures(void) { (void)failures; }

#define CHECK(cond, ...)                                                   \
  do {                                                                     \
    if (!(cond)) {                                                         \
      fprintf(stderr, "%s:%d: check failed: %s: ", __FILE__, __LINE__, #cond); \
      fprintf(stderr, __VA_ARGS__);                                        \
      fprintf(stderr, "\n");                                               \
      failures++;                                                          \
    }                                                                      \
  } while (0)

/* The status must be `want`, the last error must name `key` (fretting_last_error_key:
 * the argument, the matrix or the failure's kind) and carry a message. */
static inline void expect_error(FrettingStatus got, FrettingStatus want, const char *key, const char *what) {
  char msg[512], named[256];
  size_t len = fretting_last_error_message(msg, sizeof msg);
  fretting_last_error_key(named, sizeof named);
  CHECK(got == want, "%s: status %d, want %d (%s)", what, (int)got, (int)want, msg);
  CHECK(len > 0 && strcmp(named, key) == 0, "%s: the error names '%s', want '%s' (%s)", what, named, key, msg);
}

#define OK(call)                                                           \
  do {                                                                     \
    FrettingStatus s_ = (call);                                            \
    if (s_ != FRETTING_STATUS_OK) {                                        \
      char m_[512];                                                        \
      fretting_last_error_message(m_, sizeof m_);                          \
      fprintf(stderr, "%s:%d: %s failed with %d: %s\n", __FILE__, __LINE__, #call, (int)s_, m_); \
      exit(1);                                                             \
    }                                                                      \
  } while (0)

/* Options for one backward-Euler increment per call with the paper's contact entry and
 * wear rule (the programs that check a single increment's identities). */
static inline FrettingOptions paper_steps(void) {
  FrettingOptions o;
  OK(fretting_options_default(&o));
  o.accuracy = 0.0;
  o.contact_entry = 1;
  o.wear_rule = 1;
  return o;
}

/* The paper's punch exported by the library as raw data (0-based full CSR). */
typedef struct {
  int64_t n_dofs, nnz, n_contact;
  int64_t *row_ptr, *col_idx, *node_dofs;
  double *values, *frames, *gaps, *weights;
} RawModel;

/* `coarse` = "coarse" on the command line: the memcheck runs use a small mesh. */
static inline const FrettingPunchMesh *punch_mesh(int argc, char **argv) {
  static const FrettingPunchMesh coarse = {1.0, 4, 4, 6};
  return argc > 1 && strcmp(argv[1], "coarse") == 0 ? &coarse : NULL;
}

/* The punch on `mesh` (NULL: the paper's). */
static inline RawModel export_punch_on(int profile, const FrettingPunchMesh *mesh) {
  RawModel m;
  OK(fretting_export_punch(profile, mesh, &m.n_dofs, &m.nnz, &m.n_contact, NULL, NULL, NULL, NULL, NULL, NULL, NULL));
  m.row_ptr = malloc(sizeof(int64_t) * (size_t)(m.n_dofs + 1));
  m.col_idx = malloc(sizeof(int64_t) * (size_t)m.nnz);
  m.values = malloc(sizeof(double) * (size_t)m.nnz);
  m.node_dofs = malloc(sizeof(int64_t) * 3 * (size_t)m.n_contact);
  m.frames = malloc(sizeof(double) * 9 * (size_t)m.n_contact);
  m.gaps = malloc(sizeof(double) * (size_t)m.n_contact);
  m.weights = malloc(sizeof(double) * (size_t)m.n_contact);
  OK(fretting_export_punch(profile, mesh, &m.n_dofs, &m.nnz, &m.n_contact, m.row_ptr, m.col_idx, m.values, m.node_dofs,
                                 m.frames, m.gaps, m.weights));
  return m;
}

static inline RawModel export_punch(int profile) { return export_punch_on(profile, NULL); }

static inline void free_raw(RawModel *m) {
  free(m->row_ptr); free(m->col_idx); free(m->values); free(m->node_dofs);
  free(m->frames); free(m->gaps); free(m->weights);
}

static inline double max_rel_diff(const double *a, const double *b, size_t n) {
  double scale = 0.0, d = 0.0;
  for (size_t i = 0; i < n; i++) {
    if (fabs(b[i]) > scale) scale = fabs(b[i]);
  }
  for (size_t i = 0; i < n; i++) {
    double e = fabs(a[i] - b[i]);
    if (e > d) d = e;
  }
  return scale > 0.0 ? d / scale : d;
}
#endif
