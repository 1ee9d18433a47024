/* K's analysis reused (FrettingOptions::analysis_of): the punch's K with its values
 * doubled (a body twice as stiff) created from scratch and reusing the analysis of
 * the first K give the same solution to the last bit; at the same indentation (mu = 0.3,
 * no wear) its contact forces are twice the first body's (a linear body: to 1e-9
 * relative, the Newton tolerance being 1e-13); the reusing solver outlives the one it
 * reused; a K stored otherwise, other contact DOFs, positions given as well, a model
 * that orders its own DOFs and a half-space solver are refused by name. Prints the
 * creation times (CPU clock). `analysis coarse`: on a coarser mesh. */
#include <time.h>
#include "common.h"

static double seconds(clock_t t0) { return (double)(clock() - t0) / CLOCKS_PER_SEC; }

int main(int argc, char **argv) {
  /* "coarse" (the memcheck run): a smaller mesh. */
  const FrettingPunchMesh fine = {1.0, 6, 6, 10}, *given = punch_mesh(argc, argv), mesh = given != NULL ? *given : fine;
  RawModel m = export_punch_on(1, &mesh);
  size_t nc = (size_t)m.n_contact, nnz = (size_t)m.nnz;
  double *stiff = malloc(sizeof(double) * nnz);
  for (size_t e = 0; e < nnz; e++) stiff[e] = 2.0 * m.values[e];
  FrettingOptions opts, reuse;
  OK(fretting_options_default(&opts));
  opts.tolerance = 1e-13;
  FrettingSolver *first = NULL, *like = NULL, *fresh = NULL, *bad = NULL;
  clock_t t0 = clock();
  OK(fretting_create(m.n_dofs, m.row_ptr, m.col_idx, m.values, 0, 0, m.n_contact, m.node_dofs, m.frames, m.gaps, m.weights, 0.3, 0.0, &opts, &first));
  double t_first = seconds(t0);
  reuse = opts;
  reuse.analysis_of = first;
  t0 = clock();
  OK(fretting_create(m.n_dofs, m.row_ptr, m.col_idx, stiff, 0, 0, m.n_contact, m.node_dofs, m.frames, m.gaps, m.weights, 0.3, 0.0, &reuse, &like));
  double t_like = seconds(t0);
  t0 = clock();
  OK(fretting_create(m.n_dofs, m.row_ptr, m.col_idx, stiff, 0, 0, m.n_contact, m.node_dofs, m.frames, m.gaps, m.weights, 0.3, 0.0, &opts, &fresh));
  double t_fresh = seconds(t0);

  double *pa = malloc(sizeof(double) * 3 * nc), *pb = malloc(sizeof(double) * 3 * nc), *pc = malloc(sizeof(double) * 3 * nc);
  double worst_bits = 0.0, worst_scale = 0.0;
  for (int k = 1; k <= 10; k++) {
    double d = 7e-5 * k / 10.0;
    FrettingSolver *all[3] = {first, like, fresh};
    double *p[3] = {pa, pb, pc};
    for (int s = 0; s < 3; s++) {
      if (all[s] == NULL) continue;
      OK(fretting_set_foundation(all[s], d, 0.0, 0.0));
      OK(fretting_step(all[s], 1.0, NULL, 0));
      OK(fretting_get_state(all[s], m.n_contact, p[s], NULL, NULL, NULL, NULL));
    }
    double e = max_rel_diff(pb, pc, 3 * nc);
    if (e > worst_bits) worst_bits = e;
    if (first != NULL) {
      for (size_t r = 0; r < 3 * nc; r++) pa[r] *= 2.0;
      e = max_rel_diff(pa, pb, 3 * nc);
      if (e > worst_scale) worst_scale = e;
    }
    if (k == 5) { /* The reusing solver does not depend on the one it reused. */
      fretting_free(first);
      first = NULL;
    }
  }
  CHECK(worst_bits == 0.0, "reusing the analysis changed the solution: %.3e", worst_bits);
  CHECK(worst_scale <= 1e-9, "twice the stiffness, not twice the forces: %.3e", worst_scale);

  /* Refusals. */
  reuse.analysis_of = like;
  int64_t *turned = malloc(sizeof(int64_t) * 3 * nc);
  memcpy(turned, m.node_dofs, sizeof(int64_t) * 3 * nc);
  for (int x = 0; x < 3; x++) { int64_t t = turned[x]; turned[x] = turned[3 + x]; turned[3 + x] = t; }
  expect_error(fretting_create(m.n_dofs, m.row_ptr, m.col_idx, stiff, 0, 0, m.n_contact, turned, m.frames, m.gaps, m.weights, 0.3, 0.0, &reuse, &bad),
               FRETTING_STATUS_INVALID_ARGUMENT, "options.analysis_of.K", "other contact DOFs");
  CHECK(bad == NULL, "a refused creation left a handle");
  /* The same K stored as its upper triangle: the same pattern once read, so reused. */
  int64_t *rp = malloc(sizeof(int64_t) * (size_t)(m.n_dofs + 1)), *ci = malloc(sizeof(int64_t) * nnz);
  double *kv = malloc(sizeof(double) * nnz);
  int64_t e = 0;
  for (int64_t r = 0; r < m.n_dofs; r++) {
    rp[r] = e;
    for (int64_t q = m.row_ptr[r]; q < m.row_ptr[r + 1]; q++) {
      if (m.col_idx[q] >= r) { ci[e] = m.col_idx[q]; kv[e] = stiff[q]; e++; }
    }
  }
  rp[m.n_dofs] = e;
  FrettingSolver *upper = NULL;
  OK(fretting_create(m.n_dofs, rp, ci, kv, 1, 0, m.n_contact, m.node_dofs, m.frames, m.gaps, m.weights, 0.3, 0.0, &reuse, &upper));
  OK(fretting_set_foundation(upper, 7e-5, 0.0, 0.0));
  OK(fretting_step(upper, 1.0, NULL, 0));
  OK(fretting_get_state(upper, m.n_contact, pa, NULL, NULL, NULL, NULL));
  fretting_free(upper);
  /* Another mesh: another pattern. */
  const FrettingPunchMesh other = {1.0, 3, 3, 4};
  RawModel o = export_punch_on(1, &other);
  expect_error(fretting_create(o.n_dofs, o.row_ptr, o.col_idx, o.values, 0, 0, o.n_contact, o.node_dofs, o.frames, o.gaps, o.weights, 0.3, 0.0, &reuse, &bad),
               FRETTING_STATUS_INVALID_ARGUMENT, "options.analysis_of.K", "another mesh's K");
  free_raw(&o);
  double *xyz = calloc(3 * (size_t)m.n_dofs, sizeof(double));
  FrettingOptions both = reuse;
  both.dof_positions = xyz;
  expect_error(fretting_create(m.n_dofs, m.row_ptr, m.col_idx, stiff, 0, 0, m.n_contact, m.node_dofs, m.frames, m.gaps, m.weights, 0.3, 0.0, &both, &bad),
               FRETTING_STATUS_INVALID_ARGUMENT, "options.analysis_of", "positions and an analysis");
  expect_error(fretting_create_punch(1, &mesh, 0.3, 0.0, &reuse, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "options.analysis_of", "an analysis for the built-in punch");
  FrettingSolver *half = NULL;
  OK(fretting_create_from_scene("examples/scenes/halfspace_hertz.toml", NULL, &half));
  reuse.analysis_of = half;
  expect_error(fretting_create(m.n_dofs, m.row_ptr, m.col_idx, stiff, 0, 0, m.n_contact, m.node_dofs, m.frames, m.gaps, m.weights, 0.3, 0.0, &reuse, &bad),
               FRETTING_STATUS_INVALID_ARGUMENT, "options.analysis_of", "a half-space solver's analysis");
  fretting_free(half);
  CHECK(bad == NULL, "a refused creation left a handle");

  fretting_free(like);
  fretting_free(fresh);
  free(stiff); free(pa); free(pb); free(pc); free(turned); free(rp); free(ci); free(kv); free(xyz);
  free_raw(&m);
  if (failures == 0) {
    printf("ok: analysis reused: created in %.3f s against %.3f s from scratch (the first K %.3f s; %lld DOFs); "
           "identical solution; twice the stiffness, twice the forces to %.1e\n",
           t_like, t_fresh, t_first, (long long)m.n_dofs, worst_scale);
  }
  return failures != 0;
}
