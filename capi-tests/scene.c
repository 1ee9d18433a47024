/* The paper's block from its scene file through the C ABI: two load patterns (Q1, Q2),
 * one rigid mode held only by the contact; the normal contact force balances Q1 on the
 * 0.1 x 0.1 m top at every increment (1e-9 relative, as in tests/scenes.rs); bad input
 * to the scene functions fails with a message naming the problem. */
#include "common.h"

/* argv[1] == "short": two increments only (memcheck is ~100x slower). */
int main(int argc, char **argv) {
  int steps = (argc > 1 && strcmp(argv[1], "short") == 0) ? 2 : 12;
  FrettingSolver *h = NULL;
  const char *path = "examples/scenes/fig45_block.toml";
  OK(fretting_create_from_scene(path, NULL, &h));
  FrettingInfo info;
  OK(fretting_get_info(h, &info));
  CHECK(info.n_patterns == 2 && info.n_rigid == 1 && info.n_contact == 121, "patterns %lld rigid %lld contact %lld",
        (long long)info.n_patterns, (long long)info.n_rigid, (long long)info.n_contact);
  /* Q1 to 100 MPa in 4 increments, then one cycle of Q2: +100, -100, 0 MPa. */
  double q2[] = {0, 0, 0, 0, 5e7, 1e8, 5e7, 0, -5e7, -1e8, -5e7, 0};
  double worst = 0;
  for (int k = 0; k < steps; k++) {
    double a[2] = {k < 4 ? 2.5e7 * (k + 1) : 1e8, q2[k]};
    OK(fretting_step_loads(h, 1.0, a, 2));
    OK(fretting_get_info(h, &info));
    double expected = a[0] * 0.01;
    double err = fabs(info.force[0] - expected) / expected;
    if (err > worst) worst = err;
    CHECK(err <= 1e-9, "increment %d: sum P_n %.17g vs Q1 A %.17g", k + 1, info.force[0], expected);
  }
  if (steps == 12)
    CHECK(info.n_stick > 0 && info.n_slip > 0 && info.worn_volume > 0, "stick %lld slip %lld worn %g", (long long)info.n_stick,
          (long long)info.n_slip, info.worn_volume);

  /* Bad input: the state stays where it was. */
  double a[2] = {1e8, NAN};
  expect_error(fretting_step_loads(h, 1.0, a, 2), FRETTING_STATUS_NON_FINITE, "amplitudes[1]", "NaN amplitude");
  expect_error(fretting_step_loads(h, 1.0, a, 1), FRETTING_STATUS_INVALID_ARGUMENT, "n_amplitudes", "wrong count");
  expect_error(fretting_step_loads(h, 1.0, NULL, 2), FRETTING_STATUS_NULL_POINTER, "a", "NULL amplitudes");
  FrettingInfo after;
  OK(fretting_get_info(h, &after));
  CHECK(after.increments == steps && after.force[0] == info.force[0], "state changed by rejected steps");
  fretting_free(h);

  FrettingSolver *g = (FrettingSolver *)1;
  expect_error(fretting_create_from_scene(NULL, NULL, &g), FRETTING_STATUS_NULL_POINTER, "path", "NULL path");
  CHECK(g == NULL, "out not cleared");
  expect_error(fretting_create_from_scene("no/such/scene.toml", NULL, &g), FRETTING_STATUS_INVALID_ARGUMENT, "no/such/scene.toml",
               "missing file");
  FILE *f = fopen("target/capi-tests/bad_scene.toml", "w");
  fputs("title = \"x\"\nbody.young = 1e9\nbody.colour = \"red\"\n", f);
  fclose(f);
  /* A TOML error names the file (its message, the line and the unknown field). */
  expect_error(fretting_create_from_scene("target/capi-tests/bad_scene.toml", NULL, &g), FRETTING_STATUS_INVALID_ARGUMENT,
               "target/capi-tests/bad_scene.toml", "unknown key");
  char msg[512];
  fretting_last_error_message(msg, sizeof msg);
  CHECK(strstr(msg, "line 3") && strstr(msg, "colour"), "the message names neither line nor field: %s", msg);
  if (failures == 0) printf("scene.c: block balance worst %.2e over %d increments, bad input rejected\n", worst, steps);
  return failures != 0;
}
