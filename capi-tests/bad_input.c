/* Every bad input gives a clear status and a message that names the problem; the
 * state of a solver is unchanged by a failed call; nothing crashes. */
#include "common.h"

int main(void) {
  /* A 2-DOF K, one contact node on DOF 0 (normal) with the others constrained. */
  int64_t rp[3] = {0, 2, 4}, ci[4] = {0, 1, 0, 1}, nd[3] = {-1, -1, 0};
  double kv[4] = {2e9, -1e9, -1e9, 2e9};
  double fr[9] = {0, 0, 1, 1, 0, 0, 0, 1, 0}, g[1] = {0.0}, w[1] = {1e-4};
  FrettingSolver *h = NULL;
  OK(fretting_create(2, rp, ci, kv, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, NULL, &h));

  expect_error(fretting_create(2, rp, ci, kv, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, NULL, NULL), FRETTING_STATUS_NULL_POINTER, "out", "NULL out");
  FrettingSolver *bad = (FrettingSolver *)1;
  expect_error(fretting_create(2, NULL, ci, kv, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_NULL_POINTER, "row_ptr", "NULL row_ptr");
  CHECK(bad == NULL, "out is cleared on failure");
  expect_error(fretting_create(-2, rp, ci, kv, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "n_dofs", "negative n_dofs");
  expect_error(fretting_create(2, rp, ci, kv, 0, 0, 1, nd, fr, g, w, -0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "mu", "negative mu");
  expect_error(fretting_create(2, rp, ci, kv, 0, 0, 1, nd, fr, g, w, 0.3, -1.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "wear", "negative k");
  expect_error(fretting_create(2, rp, ci, kv, 0, 2, 1, nd, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "index_base", "index base 2");
  int64_t ci_bad[4] = {0, 7, 0, 1};
  expect_error(fretting_create(2, rp, ci_bad, kv, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "col_idx[1]", "column out of range");
  int64_t nd_bad[3] = {-1, -1, 5};
  expect_error(fretting_create(2, rp, ci, kv, 0, 0, 1, nd_bad, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "node_dofs[0][2]", "contact DOF out of range");
  double kv_nan[4] = {2e9, NAN, -1e9, 2e9};
  expect_error(fretting_create(2, rp, ci, kv_nan, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_NON_FINITE, "values[1]", "NaN in K");
  double kv_neg[4] = {-2e9, -1e9, -1e9, 2e9};
  expect_error(fretting_create(2, rp, ci, kv_neg, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_SINGULAR, "K", "indefinite K");
  double kv_sing[4] = {1e9, -1e9, -1e9, 1e9};
  expect_error(fretting_create(2, rp, ci, kv_sing, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_SINGULAR, "K", "singular K");
  double fr_bad[9] = {0, 0, 2, 1, 0, 0, 0, 1, 0};
  expect_error(fretting_create(2, rp, ci, kv, 0, 0, 1, nd, fr_bad, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "frames[0]", "bad frame");
  double w_bad[1] = {-1e-4};
  expect_error(fretting_create(2, rp, ci, kv, 0, 0, 1, nd, fr, g, w_bad, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "weights[0]", "negative weight");
  int64_t ci_low[4] = {0, 1, 0, 1};
  expect_error(fretting_create(2, rp, ci_low, kv, 1, 0, 1, nd, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "col_idx[2]", "upper flag with lower entries");
  FrettingOptions o;
  OK(fretting_options_default(&o));
  o.penalty_kind = 9;
  expect_error(fretting_create(2, rp, ci, kv, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, &o, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "options.penalty_kind", "penalty kind");
  OK(fretting_options_default(&o));
  o.tolerance = NAN;
  expect_error(fretting_create(2, rp, ci, kv, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, &o, &bad), FRETTING_STATUS_NON_FINITE, "options.tolerance.relative", "NaN tolerance");
  expect_error(fretting_create_punch(7, NULL, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "punch", "unknown punch");
  expect_error(fretting_create_punch(-1, NULL, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "punch", "negative punch");
  /* INT64_MIN with index_base 1 is below the base: a constrained component (it wrapped
   * to "out of range" before). */
  int64_t nd_min[3] = {INT64_MIN, INT64_MIN, 1}, rp1[3] = {1, 3, 5}, ci1[4] = {1, 2, 1, 2};
  FrettingSolver *hmin = NULL;
  OK(fretting_create(2, rp1, ci1, kv, 0, 1, 1, nd_min, fr, g, w, 0.3, 0.0, NULL, &hmin));
  fretting_free(hmin);
  /* DOF positions for the nested dissection: read by fretting_create only, checked. */
  double pos[6] = {0, 0, 0, 0, 0, NAN};
  OK(fretting_options_default(&o));
  CHECK(o.dof_positions == NULL, "no DOF positions by default (AMD)");
  CHECK(o.analysis_of == NULL, "no analysis to reuse by default");
  o.dof_positions = pos;
  expect_error(fretting_create(2, rp, ci, kv, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, &o, &bad), FRETTING_STATUS_NON_FINITE, "options.dof_positions[1]", "NaN DOF position");
  expect_error(fretting_create_punch(1, NULL, 0.3, 0.0, &o, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "options.dof_positions", "positions for the punch");
  pos[5] = 0.1;
  FrettingSolver *hp = NULL;
  OK(fretting_create(2, rp, ci, kv, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, &o, &hp));
  fretting_free(hp);

  /* A condensed host: 2 retained rows, the contact node's z on row 0. */
  double cm[4] = {2e9, -1e9, -1e9, 2e9}, cm_asym[4] = {2e9, -1e9, -1.2e9, 2e9}, up[2] = {1e-6, NAN};
  FrettingSolver *hc = NULL;
  OK(fretting_create_condensed(2, cm, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, 0, NULL, NULL, &hc));
  double wc[9], frc[9];
  OK(fretting_get_compliance(hc, 1, wc, frc));
  CHECK(fabs(wc[0] - 2.0 / 3e9) < 1e-12 / 3e9 && frc[2] == 1.0, "W = (K^-1)_00 along n = z");
  expect_error(fretting_get_compliance(hc, 2, wc, frc), FRETTING_STATUS_INVALID_ARGUMENT, "n_contact", "compliance buffer count");
  fretting_free(hc);
  expect_error(fretting_create_condensed(2, cm, 7, 0, 1, nd, fr, g, w, 0.3, 0.0, 0, NULL, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "kind", "unknown matrix kind");
  expect_error(fretting_create_condensed(2, NULL, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, 0, NULL, NULL, &bad), FRETTING_STATUS_NULL_POINTER, "matrix", "NULL matrix");
  expect_error(fretting_create_condensed(2, cm_asym, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, 0, NULL, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "condensed", "asymmetric condensed matrix");
  expect_error(fretting_create_condensed(2, cm, 1, 0, 1, nd_bad, fr, g, w, 0.3, 0.0, 0, NULL, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "node_dofs[0][2]", "contact row out of range");
  expect_error(fretting_create_condensed(2, cm, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, 1, up, NULL, &bad), FRETTING_STATUS_NON_FINITE, "pattern_u[0].u[1]", "NaN pattern displacement");
  expect_error(fretting_create_condensed(2, cm, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, 1, NULL, NULL, &bad), FRETTING_STATUS_NULL_POINTER, "pattern_u", "NULL patterns");
  double cm_neg[4] = {-2e9, 1e9, 1e9, -2e9};
  expect_error(fretting_create_condensed(2, cm_neg, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, 0, NULL, NULL, &bad), FRETTING_STATUS_SINGULAR, "condensed: K", "indefinite condensed stiffness");

  /* Facet surfaces: a unit square of two triangles and the nodes' weights and frames. */
  double sq[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, sw[4], sf[36];
  int64_t tri[8] = {0, 1, 2, -1, 0, 2, 3, -1}, quad_bad[4] = {0, 1, 2, 4};
  OK(fretting_surface_facets(4, sq, 2, tri, 0, 0, NULL, NULL, sw, sf));
  CHECK(fabs(sw[0] + sw[1] + sw[2] + sw[3] - 1.0) < 1e-15 && fabs(sw[0] - 1.0 / 3) < 1e-15 && fabs(sw[1] - 1.0 / 6) < 1e-15, "triangle weights: a third of each");
  CHECK(sf[2] == 1.0 && sf[3] == 1.0 && sf[7] == 1.0, "frame n = z, t = x, o = y");
  expect_error(fretting_surface_facets(4, sq, 1, quad_bad, 0, 0, NULL, NULL, sw, sf), FRETTING_STATUS_INVALID_ARGUMENT, "facets[0][3]", "facet node out of range");
  expect_error(fretting_surface_facets(4, sq, 2, tri, 1, 0, NULL, NULL, sw, sf), FRETTING_STATUS_INVALID_ARGUMENT, "facets[0][0]", "0-based facets as 1-based");
  expect_error(fretting_surface_facets(4, sq, 2, tri, 0, 0, NULL, NULL, NULL, sf), FRETTING_STATUS_NULL_POINTER, "weights", "NULL weights");
  expect_error(fretting_surface_facets(4, NULL, 2, tri, 0, 0, NULL, NULL, sw, sf), FRETTING_STATUS_NULL_POINTER, "xyz", "NULL xyz");
  expect_error(fretting_surface_facets(4, sq, 2, tri, 0, 1, NULL, NULL, sw, sf), FRETTING_STATUS_NULL_POINTER, "planes", "NULL planes");
  expect_error(fretting_surface_facets(4, sq, 1, tri, 0, 0, NULL, NULL, sw, sf), FRETTING_STATUS_INVALID_ARGUMENT, "nodes[3]", "node without facet");
  double slide[3] = {0, 2, 0}, zero[3] = {0, 0, 0}, along_n[3] = {0.05, 0, 1};
  OK(fretting_surface_facets(4, sq, 2, tri, 0, 0, NULL, slide, sw, sf));
  CHECK(sf[2] == 1.0 && sf[4] == 1.0 && sf[6] == -1.0, "tangent y: frame n = z, t = y, o = -x");
  expect_error(fretting_surface_facets(4, sq, 2, tri, 0, 0, NULL, zero, sw, sf), FRETTING_STATUS_INVALID_ARGUMENT, "tangent", "zero tangent direction");
  expect_error(fretting_surface_facets(4, sq, 2, tri, 0, 0, NULL, along_n, sw, sf), FRETTING_STATUS_INVALID_ARGUMENT, "nodes[0]", "tangent direction along the normal");
  sq[4] = NAN;
  expect_error(fretting_surface_facets(4, sq, 2, tri, 0, 0, NULL, NULL, sw, sf), FRETTING_STATUS_NON_FINITE, "nodes[1]", "NaN coordinate");

  FrettingPunchMesh mesh = {1.0, 0, 2, 4};
  expect_error(fretting_create_punch(1, &mesh, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "mesh.patch", "empty patch");
  mesh.patch = 4;
  mesh.size = 0.05;
  expect_error(fretting_create_punch(1, &mesh, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "mesh.size", "block smaller than the patch");

  /* Input that was silently accepted before (issue 12). */
  int64_t rp3[4] = {0, 2, 4, 5}, ci3[5] = {0, 1, 0, 1, 2}, nd3[6] = {-1, -1, 0, -1, -1, 2};
  double kv3[5] = {2e9, -1e9, -1.5e9, 2e9, 1e9}, fr3[18] = {0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 0, 0, 1, 0};
  double g3[2] = {0, 0}, w3[2] = {1e-4, 1e-4};
  expect_error(fretting_create(3, rp3, ci3, kv3, 0, 0, 2, nd3, fr3, g3, w3, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "values", "asymmetric full K (worst pair named)");
  int64_t rpl[4] = {0, 1, 3, 4}, cil[4] = {0, 0, 1, 2};
  double kvl[4] = {2e9, -1e9, 2e9, 1e9};
  expect_error(fretting_create(3, rpl, cil, kvl, 0, 0, 2, nd3, fr3, g3, w3, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "values", "lower triangle flagged as full");
  int64_t nd_twice[3] = {-1, 0, 0};
  expect_error(fretting_create(2, rp, ci, kv, 0, 0, 1, nd_twice, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "node_dofs[0]", "one DOF twice in a node");
  int64_t nd_shared[6] = {-1, -1, 0, -1, -1, 0};
  int64_t rp2d[3] = {0, 2, 4}, ci2d[4] = {0, 1, 0, 1};
  expect_error(fretting_create(2, rp2d, ci2d, kv, 0, 0, 2, nd_shared, fr3, g3, w3, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "node_dofs[0]", "one DOF shared by two nodes");
  int64_t ci_one[4] = {1, 2, 1, 2}, nd_one[3] = {0, 0, 1};
  expect_error(fretting_create(2, rp, ci_one, kv, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "col_idx[1]", "1-based columns with index_base 0");
  expect_error(fretting_create(2, rp, ci, kv, 0, 1, 1, nd_one, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "row_ptr[0]", "0-based arrays with index_base 1");
  expect_error(fretting_create(2, rp, ci, kv, 0, 0, 1, nd, fr, g, w, NAN, 0.0, NULL, &bad), FRETTING_STATUS_NON_FINITE, "mu", "NaN mu");
  expect_error(fretting_create(2, rp, ci, kv, 0, 0, 1, nd, fr, g, w, 0.3, INFINITY, NULL, &bad), FRETTING_STATUS_NON_FINITE, "wear", "infinite k");
  expect_error(fretting_create(2, rp, ci, kv, 0, 0, (int64_t)1 << 40, nd, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "n_contact", "absurd n_contact");
  expect_error(fretting_create((int64_t)1 << 40, rp, ci, kv, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "n_dofs", "absurd n_dofs");
  expect_error(fretting_create(0, rp, ci, kv, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "n_dofs", "zero DOFs (the message says the rule)");
  FrettingPunchMesh nan_mesh = {NAN, 4, 4, 4};
  expect_error(fretting_create_punch(1, &nan_mesh, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_NON_FINITE, "mesh.size", "NaN mesh size");
  FrettingPunchMesh huge = {1.0, 2000000000, 2000000000, 2000000000};
  expect_error(fretting_create_punch(1, &huge, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "elements", "absurd punch mesh");

  /* Absurd counts (2^31, 2^32, 2^40, INT64_MAX / 8) for every count of the creating
   * functions, with the small arrays above: refused by name, never an allocation abort
   * or a read past the buffers (n_planes and n_patterns of 2^40 did both). */
  int64_t absurd[4] = {(int64_t)1 << 31, (int64_t)1 << 32, (int64_t)1 << 40, INT64_MAX / 8};
  for (int k = 0; k < 4; k++) {
    int64_t n = absurd[k];
    expect_error(fretting_create(n, rp, ci, kv, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "n_dofs", "absurd n_dofs");
    expect_error(fretting_create(2, rp, ci, kv, 0, 0, n, nd, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "n_contact", "absurd n_contact");
    expect_error(fretting_surface_facets(n, sq, 2, tri, 0, 0, NULL, NULL, sw, sf), FRETTING_STATUS_INVALID_ARGUMENT, "n_contact", "absurd facet n_contact");
    expect_error(fretting_surface_facets(4, sq, n, tri, 0, 0, NULL, NULL, sw, sf), FRETTING_STATUS_INVALID_ARGUMENT, "n_facets", "absurd n_facets");
    double plane[4] = {0, 1, 0, 0};
    expect_error(fretting_surface_facets(4, sq, 2, tri, 0, n, plane, NULL, sw, sf), FRETTING_STATUS_INVALID_ARGUMENT, "planes", "absurd n_planes");
    expect_error(fretting_create_condensed(n, cm, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, 0, NULL, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "n_rows", "absurd n_rows");
    expect_error(fretting_create_condensed(2, cm, 0, 0, n, nd, fr, g, w, 0.3, 0.0, 0, NULL, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "n_contact", "absurd condensed n_contact");
    expect_error(fretting_create_condensed(2, cm, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, n, up, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "pattern_u", "absurd n_patterns");
  }
  /* Zero counts where at least one is needed. */
  expect_error(fretting_create(2, rp, ci, kv, 0, 0, 0, nd, fr, g, w, 0.3, 0.0, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "n_contact", "no contact node");
  expect_error(fretting_surface_facets(0, sq, 2, tri, 0, 0, NULL, NULL, sw, sf), FRETTING_STATUS_INVALID_ARGUMENT, "n_contact", "no facet node");
  expect_error(fretting_surface_facets(4, sq, 0, tri, 0, 0, NULL, NULL, sw, sf), FRETTING_STATUS_INVALID_ARGUMENT, "n_facets", "no facet");
  expect_error(fretting_create_condensed(0, cm, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, 0, NULL, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "n_rows", "no condensed row");
  expect_error(fretting_create_condensed(2, cm, 0, 0, 0, nd, fr, g, w, 0.3, 0.0, 0, NULL, NULL, &bad), FRETTING_STATUS_INVALID_ARGUMENT, "n_contact", "no condensed contact node");

  /* Steps: the state survives every failed call. */
  double f[2] = {0.0, 1e5};
  OK(fretting_step(h, 1.0, f, 2));
  size_t size = 0;
  OK(fretting_checkpoint_size(h, &size));
  unsigned char *before = malloc(size), *after = malloc(size);
  OK(fretting_checkpoint_save(h, before, size));
  expect_error(fretting_step(NULL, 1.0, f, 2), FRETTING_STATUS_NULL_POINTER, "solver", "NULL handle");
  expect_error(fretting_step(h, 1.0, f, 3), FRETTING_STATUS_INVALID_ARGUMENT, "F", "wrong F length");
  expect_error(fretting_step(h, 1.0, NULL, 2), FRETTING_STATUS_NULL_POINTER, "F", "NULL F");
  double fnan[2] = {0.0, NAN};
  expect_error(fretting_step(h, 1.0, fnan, 2), FRETTING_STATUS_NON_FINITE, "F[1]", "NaN F");
  expect_error(fretting_step(h, -1.0, f, 2), FRETTING_STATUS_INVALID_ARGUMENT, "dt", "negative dt");
  expect_error(fretting_step(h, 0.0, f, 2), FRETTING_STATUS_INVALID_ARGUMENT, "dt", "zero dt");
  expect_error(fretting_step(h, NAN, f, 2), FRETTING_STATUS_NON_FINITE, "dt", "NaN dt");
  expect_error(fretting_get_state(h, 0, NULL, NULL, NULL, NULL, NULL), FRETTING_STATUS_BUFFER_TOO_SMALL, "n_contact", "buffers too small");
  expect_error(fretting_set_foundation(h, NAN, 0, 0), FRETTING_STATUS_NON_FINITE, "foundation.d_n", "NaN foundation");
  expect_error(fretting_get_state(h, 5, NULL, NULL, NULL, NULL, NULL), FRETTING_STATUS_INVALID_ARGUMENT, "n_contact", "too many nodes");
  expect_error(fretting_get_info(h, NULL), FRETTING_STATUS_NULL_POINTER, "info", "NULL info");
  expect_error(fretting_get_displacement(h, NULL, NULL, 2), FRETTING_STATUS_NULL_POINTER, "u", "NULL u");
  expect_error(fretting_checkpoint_save(h, before, 3), FRETTING_STATUS_BUFFER_TOO_SMALL, "checkpoint", "small buffer");
  unsigned char junk[64] = {0};
  expect_error(fretting_checkpoint_restore(h, junk, sizeof junk), FRETTING_STATUS_INVALID_ARGUMENT, "checkpoint", "junk checkpoint");
  /* A good image with a length passed too large: refused from its header, not read past. */
  size_t lens[2] = {size + 1, size + ((size_t)1 << 31)};
  for (int k = 0; k < 2; k++)
    expect_error(fretting_checkpoint_restore(h, before, lens[k]), FRETTING_STATUS_INVALID_ARGUMENT, "checkpoint", "checkpoint length too large");
  expect_error(fretting_checkpoint_restore(h, before, SIZE_MAX / 8), FRETTING_STATUS_INVALID_ARGUMENT, "buf", "checkpoint length beyond memory");
  /* Counts of the step and query functions far from the model's, 0 and 1 among them:
   * refused before use (fretting_step with n = 0 is a step without F: not tried). */
  int64_t counts[6] = {0, 3, (int64_t)1 << 31, (int64_t)1 << 32, (int64_t)1 << 40, INT64_MAX / 8};
  double amp[1] = {0.0}, u_out[2];
  int32_t edge1[1] = {0};
  for (int k = 0; k < 6; k++) {
    int64_t n = counts[k];
    if (n > 0)
      expect_error(fretting_step(h, 1.0, f, n), FRETTING_STATUS_INVALID_ARGUMENT, "F", "absurd F length");
    if (n > 1)
      expect_error(fretting_get_state(h, n, NULL, NULL, NULL, NULL, NULL), FRETTING_STATUS_INVALID_ARGUMENT, "n_contact", "absurd state count");
    expect_error(fretting_get_displacement(h, f, u_out, n), FRETTING_STATUS_INVALID_ARGUMENT, "n_dofs", "absurd displacement count");
    expect_error(fretting_set_patch_edge(h, edge1, n), FRETTING_STATUS_INVALID_ARGUMENT, "n_contact", "absurd edge count");
    if (n > 0)
      expect_error(fretting_step_loads(h, 1.0, amp, n), FRETTING_STATUS_INVALID_ARGUMENT, "n_amplitudes", "absurd amplitude count");
    double wbuf[9];
    if (n != 1)
      expect_error(fretting_get_compliance(h, n, wbuf, NULL), FRETTING_STATUS_INVALID_ARGUMENT, "n_contact", "absurd compliance count");
  }
  /* Every flipped byte and every NaN written into the image is refused. */
  unsigned char *corrupt = malloc(size);
  int accepted = 0;
  for (size_t off = 0; off < size; off++) {
    memcpy(corrupt, before, size);
    corrupt[off] ^= 0x10;
    accepted += fretting_checkpoint_restore(h, corrupt, size) == FRETTING_STATUS_OK;
  }
  double nan = NAN;
  for (size_t off = 0; off + 8 <= size; off += 8) {
    memcpy(corrupt, before, size);
    memcpy(corrupt + off, &nan, 8);
    accepted += fretting_checkpoint_restore(h, corrupt, size) == FRETTING_STATUS_OK;
  }
  CHECK(accepted == 0, "%d corrupted checkpoints accepted", accepted);
  expect_error(fretting_checkpoint_restore(h, corrupt, size), FRETTING_STATUS_INVALID_ARGUMENT, "checkpoint", "NaN in the checkpoint");
  free(corrupt);
  /* A checkpoint of another model with the same node count: refused by its fingerprint. */
  double kv_other[4] = {3e9, -1e9, -1e9, 2e9};
  FrettingSolver *other = NULL;
  OK(fretting_create(2, rp, ci, kv_other, 0, 0, 1, nd, fr, g, w, 0.3, 0.0, NULL, &other));
  expect_error(fretting_checkpoint_restore(other, before, size), FRETTING_STATUS_INVALID_ARGUMENT, "checkpoint", "checkpoint of another model");
  /* ... which fretting_checkpoint_carry takes (the same nodes on a changed body). */
  expect_error(fretting_checkpoint_carry(other, NULL, size), FRETTING_STATUS_NULL_POINTER, "buf", "NULL carried checkpoint");
  expect_error(fretting_checkpoint_carry(other, junk, sizeof junk), FRETTING_STATUS_INVALID_ARGUMENT, "checkpoint", "junk carried checkpoint");
  OK(fretting_checkpoint_carry(other, before, size));
  double p_h[3], p_other[3];
  OK(fretting_get_state(h, 1, p_h, NULL, NULL, NULL, NULL));
  OK(fretting_get_state(other, 1, p_other, NULL, NULL, NULL, NULL));
  CHECK(memcmp(p_h, p_other, sizeof p_h) == 0, "carried forces differ");
  fretting_free(other);
  OK(fretting_checkpoint_save(h, after, size));
  CHECK(memcmp(before, after, size) == 0, "failed calls changed the state");
  /* The node carries the reaction of the coupling spring: P_n = 1e9 * (1e5 / 2e9) = 5e4 N. */
  FrettingInfo info;
  OK(fretting_get_info(h, &info));
  CHECK(fabs(info.force[0] - 5e4) < 1e-6, "force %.9e", info.force[0]);
  /* The good paths on the small model too, for memcheck: restore, state, displacement. */
  OK(fretting_checkpoint_restore(h, before, size));
  double p[3], pr[1], sl[2], wg[1], u[2];
  int32_t st[1];
  OK(fretting_get_state(h, 1, p, pr, sl, wg, st));
  CHECK(st[0] == FRETTING_CONTACT_STICK && fabs(pr[0] - 5e4 / 1e-4) < 1e-3, "status %d pressure %g", st[0], pr[0]);
  OK(fretting_get_displacement(h, f, u, 2));
  CHECK(fabs(u[1] - 5e-5) < 1e-15 && fabs(u[0]) < 1e-18, "u = (%g, %g)", u[0], u[1]);
  /* Message length query and truncation. */
  fretting_step(h, 1.0, f, 3);
  size_t full = fretting_last_error_message(NULL, 0);
  char tiny[8];
  CHECK(fretting_last_error_message(tiny, sizeof tiny) == full && strlen(tiny) == 7, "truncation");
  fretting_free(NULL);
  fretting_free(h);
  free(before); free(after);
  printf("bad_input.c: %s\n", failures ? "FAILED" : "all bad inputs rejected");
  return failures != 0;
}
