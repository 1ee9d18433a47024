/* Contact reaching the edge of the contact patch: counted in n_edge_contact, or with
 * options.patch_edge = 1 refused with the state untouched; fretting_set_patch_edge
 * marks (and unmarks) the edge of a caller's patch and refuses bad flags. The paper's
 * first punch (R = 100 m on its 0.1 m patch): 0.05 mm of indentation gives a Hertz
 * contact radius of 0.071 m (inside), 0.2 mm one of 0.14 m (beyond the patch).
 * Argument "coarse" for a small mesh. */
#include "common.h"

static FrettingInfo indent(FrettingSolver *h, double d) {
  FrettingInfo info;
  OK(fretting_set_foundation(h, d, 0.0, 0.0));
  OK(fretting_step(h, 1.0, NULL, 0));
  OK(fretting_get_info(h, &info));
  return info;
}

int main(int argc, char **argv) {
  const FrettingPunchMesh *mesh = punch_mesh(argc, argv);
  int64_t side = (mesh ? mesh->patch : 10) + 1; /* nodes along each side of the patch */
  FrettingSolver *h = NULL;
  OK(fretting_create_punch(1, mesh, 0.0, 0.0, NULL, &h));
  FrettingInfo info = indent(h, 5e-5);
  CHECK(info.n_edge_contact == 0, "inside the patch: %lld edge nodes", (long long)info.n_edge_contact);
  info = indent(h, 2e-4);
  /* The built-in punch marks the sides x = 0.1 and y = 0.1 (not the symmetry planes). */
  CHECK(info.n_edge_contact == 2 * side - 1, "beyond the patch: %lld edge nodes, want %lld", (long long)info.n_edge_contact,
        (long long)(2 * side - 1));
  int64_t nc = info.n_contact;
  int32_t *edge = calloc((size_t)nc, sizeof(int32_t));
  expect_error(fretting_set_patch_edge(h, edge, nc - 1), FRETTING_STATUS_INVALID_ARGUMENT, "n_contact", "short edge flags");
  expect_error(fretting_set_patch_edge(h, NULL, nc), FRETTING_STATUS_NULL_POINTER, "edge", "NULL edge flags");
  edge[3] = 2;
  expect_error(fretting_set_patch_edge(h, edge, nc), FRETTING_STATUS_INVALID_ARGUMENT, "edge[3]", "edge flag 2");
  edge[3] = 0;
  OK(fretting_set_patch_edge(h, edge, nc)); /* unmarked: nothing to count */
  OK(fretting_get_info(h, &info));
  CHECK(info.n_edge_contact == 0, "unmarked: %lld", (long long)info.n_edge_contact);
  for (int64_t i = 0; i < nc; i++) edge[i] = (i % side == side - 1) || (i / side == side - 1);
  OK(fretting_set_patch_edge(h, edge, nc)); /* marked by the caller as the library does */
  OK(fretting_get_info(h, &info));
  CHECK(info.n_edge_contact == 2 * side - 1, "marked by the caller: %lld", (long long)info.n_edge_contact);
  fretting_free(h);

  FrettingOptions opts;
  OK(fretting_options_default(&opts));
  CHECK(opts.patch_edge == 0, "default patch_edge %d", opts.patch_edge);
  opts.patch_edge = 2;
  expect_error(fretting_create_punch(1, mesh, 0.0, 0.0, &opts, &h), FRETTING_STATUS_INVALID_ARGUMENT, "options.patch_edge", "patch_edge 2");
  opts.patch_edge = 1;
  OK(fretting_create_punch(1, mesh, 0.0, 0.0, &opts, &h));
  info = indent(h, 5e-5);
  double *before = malloc(sizeof(double) * 3 * (size_t)nc), *after = malloc(sizeof(double) * 3 * (size_t)nc);
  OK(fretting_get_state(h, nc, before, NULL, NULL, NULL, NULL));
  OK(fretting_set_foundation(h, 2e-4, 0.0, 0.0));
  expect_error(fretting_step(h, 1.0, NULL, 0), FRETTING_STATUS_NOT_CONVERGED, "patch_edge", "strict edge");
  FrettingInfo kept;
  OK(fretting_get_info(h, &kept));
  OK(fretting_get_state(h, nc, after, NULL, NULL, NULL, NULL));
  CHECK(kept.increments == 1 && memcmp(before, after, sizeof(double) * 3 * (size_t)nc) == 0, "the refused increment changed the state");
  printf("edge.c: %lld of %lld nodes at the patch edge in contact, refused with patch_edge = 1 %s\n", (long long)(2 * side - 1),
         (long long)nc, failures ? "FAILED" : "ok");
  fretting_free(h);
  free(edge); free(before); free(after);
  return failures != 0;
}
