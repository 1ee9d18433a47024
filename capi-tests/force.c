/* Force control through the C ABI (fretting_set_drive): the paper's first punch on a
 * coarse mesh is indented by position, then a fresh solver is driven by the force that
 * indentation needed and must find the same indentation (1e-9) and forces; a
 * tangential force beyond mu P fails the step and leaves the state; bad drives are
 * refused; a checkpoint keeps the drive. A foundation frame of its own
 * (fretting_set_foundation_frame), turned by 0.2 rad about y from the punch's nodes'
 * (z, x, y): its approach d is the nodes' (d cos, -d sin), to round-off, and driven by
 * the rig's force along its normal (force_global . n) it finds the same approach;
 * frames not orthonormal, or half given, are refused. */
#include "common.h"

/* The punch indented along a foundation frame turned about y by `theta`. */
static void turned_frame(const FrettingPunchMesh *mesh, FrettingOptions *o) {
  double theta = 0.2, c = cos(theta), s = sin(theta), d = 5e-5;
  double n[3] = {s, 0, c}, t[3] = {c, 0, -s};
  FrettingSolver *own = NULL, *turned = NULL, *forced = NULL;
  OK(fretting_create_punch(1, mesh, 0.3, 0.0, o, &own));
  OK(fretting_create_punch(1, mesh, 0.3, 0.0, o, &turned));
  OK(fretting_create_punch(1, mesh, 0.3, 0.0, o, &forced));
  OK(fretting_set_foundation_frame(turned, n, t));
  OK(fretting_set_foundation_frame(forced, n, t));
  FrettingInfo a, b, f;
  for (int k = 1; k <= 3; k++) {
    double dk = d * k / 3;
    OK(fretting_set_foundation(own, dk * c, -dk * s, 0));
    OK(fretting_set_foundation(turned, dk, 0, 0));
    OK(fretting_step(own, 1.0, NULL, 0));
    OK(fretting_step(turned, 1.0, NULL, 0));
    OK(fretting_get_info(own, &a));
    OK(fretting_get_info(turned, &b));
    double rig = a.force_global[0] * n[0] + a.force_global[1] * n[1] + a.force_global[2] * n[2];
    OK(fretting_set_drive(forced, 0, 1, rig));
    OK(fretting_set_drive(forced, 1, 0, 0.0));
    OK(fretting_step(forced, 1.0, NULL, 0));
    OK(fretting_get_info(forced, &f));
    for (int i = 0; i < 3; i++) {
      CHECK(fabs(b.force[i] - a.force[i]) <= 1e-10 * a.force[0], "increment %d: the turned frame's force %d", k, i);
      CHECK(fabs(f.force[i] - a.force[i]) <= 1e-8 * a.force[0], "increment %d: the force-driven force %d", k, i);
    }
    CHECK(fabs(f.foundation[0] - dk) <= 1e-8 * dk, "increment %d: approach %.9e for %.9e", k, f.foundation[0], dk);
    CHECK(fabs(a.force[1]) > 1e-3 * a.force[0], "increment %d: the turned approach slides the nodes", k);
  }
  double skew[3] = {1, 0.1, 0};
  expect_error(fretting_set_foundation_frame(turned, n, skew), FRETTING_STATUS_INVALID_ARGUMENT, "foundation_frame", "not orthogonal");
  expect_error(fretting_set_foundation_frame(turned, n, NULL), FRETTING_STATUS_NULL_POINTER, "t", "half a frame");
  OK(fretting_set_foundation_frame(turned, NULL, NULL));
  fretting_free(own);
  fretting_free(turned);
  fretting_free(forced);
}

int main(void) {
  FrettingPunchMesh mesh = {1.0, 4, 4, 6};
  FrettingSolver *a = NULL, *b = NULL;
  /* One increment per call: the two drives then take the same backward-Euler steps. */
  FrettingOptions o = paper_steps();
  OK(fretting_create_punch(1, &mesh, 0.3, 0.0, &o, &a));
  OK(fretting_create_punch(1, &mesh, 0.3, 0.0, &o, &b));
  FrettingInfo ia, ib;
  double d = 7e-5;
  for (int k = 1; k <= 4; k++) {
    OK(fretting_set_foundation(a, d * k / 4, 0, 0));
    OK(fretting_step(a, 1.0, NULL, 0));
    OK(fretting_get_info(a, &ia));
    OK(fretting_set_drive(b, 0, 1, ia.force[0]));
    OK(fretting_step(b, 1.0, NULL, 0));
    OK(fretting_get_info(b, &ib));
    CHECK(fabs(ib.foundation[0] - d * k / 4) <= 1e-9 * d, "the force-driven indentation is the position-driven one");
    CHECK(fabs(ib.force[0] - ia.force[0]) <= 1e-9 * ia.force[0], "the prescribed normal force is carried");
  }
  CHECK(ia.foundation[0] == d, "a position-driven direction reports its position");
  /* A checkpoint keeps the drive: restored, the next step is the same. */
  size_t size = 0;
  OK(fretting_checkpoint_size(b, &size));
  uint8_t *buf = malloc(size);
  OK(fretting_checkpoint_save(b, buf, size));
  /* Beyond mu P the foundation slides off: the step fails, the state stays. */
  OK(fretting_set_drive(b, 1, 1, 0.31 * ib.force[0]));
  expect_error(fretting_step(b, 1.0, NULL, 0), FRETTING_STATUS_NOT_CONVERGED, "sliding", "tangential force beyond mu P");
  FrettingInfo after;
  OK(fretting_get_info(b, &after));
  CHECK(after.increments == ib.increments && after.foundation[0] == ib.foundation[0], "a failed step leaves the state");
  /* Within mu P it holds; the foundation moves along +t for a positive force. */
  OK(fretting_set_drive(b, 1, 1, 0.15 * ib.force[0]));
  OK(fretting_step(b, 1.0, NULL, 0));
  OK(fretting_get_info(b, &after));
  CHECK(after.foundation[1] > 0 && fabs(after.force[1] + 0.15 * ib.force[0]) <= 1e-9 * ib.force[0], "Q = 0.15 P held, sum P_t = -Q");
  OK(fretting_checkpoint_restore(b, buf, size));
  OK(fretting_get_info(b, &after));
  CHECK(after.increments == ib.increments, "restored");
  expect_error(fretting_set_drive(b, 3, 1, 1.0), FRETTING_STATUS_INVALID_ARGUMENT, "direction", "direction out of range");
  expect_error(fretting_set_drive(b, 0, 2, 1.0), FRETTING_STATUS_INVALID_ARGUMENT, "kind", "unknown kind");
  expect_error(fretting_set_drive(b, 0, 1, NAN), FRETTING_STATUS_NON_FINITE, "value", "NaN force");
  expect_error(fretting_set_drive(NULL, 0, 1, 1.0), FRETTING_STATUS_NULL_POINTER, "solver", "NULL handle");
  free(buf);
  fretting_free(a);
  fretting_free(b);
  turned_frame(&mesh, &o);
  printf("force.c: force-driven indentation equals the position-driven one; gross sliding refused; a turned foundation frame moves it rigidly\n");
  return failures != 0;
}
