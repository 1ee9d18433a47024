/* The paper's Fig. 3 problem driven as a legacy FE host drives it: punch 3's K, contact
 * DOFs, frames, gaps and weights exported by the library (like punch.c), indented to
 * 0.07 mm and withdrawn in the paper's 20 host steps per cycle (mu = 0.3, k = 1e-8 1/Pa,
 * the paper's penalty and tolerance), every cycle computed, at the default options
 * (accuracy 1e-2: each host step sub-divided as step doubling needs).
 *
 *   fig3_host                 20 cycles on the paper's mesh, against the time-converged
 *                             worn volume (REFERENCE): within 2 %
 *   fig3_host small           the accuracy honoured on a small half-space fretting
 *                             model (fretting_small): at accuracies 0.1, 0.05, 0.025 the
 *                             worn volume's error against fixed steps of 16 and 64 times
 *                             as many increments, extrapolated, is at most twice the
 *                             accuracy (the factor of tests/time_accuracy.rs)
 *   fig3_host CYCLES ACCURACY STEPS   one run, printed (accuracy 0: one increment per step)
 */
#include "common.h"
#include <time.h>

/* The worn volume after 20 cycles on the paper's mesh, converged in time: one increment
 * per host step at 320, 640, 1280 steps per cycle give 1.52575, 1.52794, 1.52914e-8 m^3
 * (first order: the differences halve, 2.19e-11 and 1.20e-11), extrapolated to
 * 1.5305e-8 within 2e-4 (`fig3_host 20 0 1280`, docs/time-study.md). */
#define REFERENCE 1.5305e-8

typedef struct {
  double worn, estimate, seconds;
  long substeps;
} Result;

static Result run(const RawModel *m, int cycles, double accuracy, int steps) {
  FrettingOptions opts;
  OK(fretting_options_default(&opts));
  if (accuracy >= 0.0) opts.accuracy = accuracy;
  opts.penalty_kind = 1; /* r_i = 1e12 I_i, theta <= 1e-2 N^2 (Sect. 4.3) */
  opts.penalty_value = 1e12;
  opts.paper_theta = 1e-2;
  FrettingSolver *h = NULL;
  OK(fretting_create(m->n_dofs, m->row_ptr, m->col_idx, m->values, 0, 0, m->n_contact, m->node_dofs, m->frames,
                     m->gaps, m->weights, 0.3, 1e-8, &opts, &h));
  clock_t t0 = clock();
  Result r = {0.0, 0.0, 0.0, 0};
  FrettingInfo info;
  for (int c = 0; c < cycles; c++)
    for (int k = 1; k <= steps; k++) {
      int half = steps / 2, up = k <= half ? k : steps - k;
      OK(fretting_set_foundation(h, 7e-5 * up / half, 0.0, 0.0));
      OK(fretting_step(h, 1.0 / steps, NULL, 0));
      OK(fretting_get_info(h, &info));
      r.substeps += info.substeps;
      r.estimate += info.worn_volume_error_step;
    }
  r.seconds = (double)(clock() - t0) / CLOCKS_PER_SEC;
  r.worn = info.worn_volume;
  fretting_free(h);
  printf("%d cycles of %d host steps at accuracy %g: worn volume %.5e m^3, %ld backward-Euler increments (%.2f per "
         "step), estimated time error %.2e m^3 (%.2f %%), %.2f s\n",
         cycles, steps, opts.accuracy, r.worn, r.substeps, (double)r.substeps / (cycles * steps), r.estimate,
         100.0 * r.estimate / r.worn, r.seconds);
  return r;
}

/* A small fretting model: a 100 m sphere on a 10 x 5 half-space grid (symmetry y = 0),
 * mu = 0.4, k = 2e-9 1/Pa, indented to 0.07 mm in 3 host steps, then 3 cycles of
 * tangential motion 0 -> A -> -A -> 0 (A = 10 um, partial to gross slip), `per_ramp`
 * host steps per quarter cycle, each host step split into `times` equal calls. */
static double fretting_small(double accuracy, int per_ramp, int times) {
  const char *path = "target/capi-tests/small_fretting.toml";
  FILE *f = fopen(path, "w");
  fputs("title = \"small fretting\"\n[body]\nmodel = \"half-space\"\nyoung = 210e9\npoisson = 0.3\nsymmetry = [\"ymin\"]\n"
        "[contact]\nregion = [[-0.12, 0.12], [0.0, 0.12]]\nelements = [10, 5]\nprofile = { kind = \"sphere\", radius = 100.0 }\n"
        "mu = 0.4\nwear = 2e-9\n[[program]]\nkind = \"ramp\"\nincrements = 1\nindentation = 7e-5\n", f);
  fclose(f);
  FrettingOptions opts;
  OK(fretting_options_default(&opts));
  opts.accuracy = accuracy;
  opts.max_cuts = 4;
  FrettingSolver *h = NULL;
  OK(fretting_create_from_scene(path, &opts, &h));
  double d_t = 0.0, a = 1e-5, quarter[5] = {0.0, a, 0.0, -a, 0.0};
  for (int k = 1; k <= 3 * times; k++) {
    OK(fretting_set_foundation(h, 7e-5 * k / (3.0 * times), 0.0, 0.0));
    OK(fretting_step(h, 1.0, NULL, 0));
  }
  for (int c = 0; c < 3; c++)
    for (int q = 0; q < 4; q++)
      for (int k = 1; k <= per_ramp * times; k++) {
        d_t = quarter[q] + (quarter[q + 1] - quarter[q]) * k / (double)(per_ramp * times);
        OK(fretting_set_foundation(h, 7e-5, d_t, 0.0));
        OK(fretting_step(h, 1.0, NULL, 0));
      }
  FrettingInfo info;
  OK(fretting_get_info(h, &info));
  fretting_free(h);
  return info.worn_volume;
}

/* The accuracy honoured on the small model: error at most twice the accuracy against
 * fixed steps of 16 and 64 times as many increments, extrapolated (first order). */
static void small(void) {
  const int per_ramp = 3;
  double v16 = fretting_small(0.0, per_ramp, 16), v64 = fretting_small(0.0, per_ramp, 64);
  double reference = v64 + (v64 - v16) / 3.0, fixed = fretting_small(0.0, per_ramp, 1);
  printf("reference %.6e m^3 (64 times the increments %+.3f %%); fixed steps %+.2f %%\n", reference,
         100.0 * (v64 / reference - 1.0), 100.0 * (fixed / reference - 1.0));
  double accuracy[3] = {0.1, 0.05, 0.025};
  for (int i = 0; i < 3; i++) {
    double error = fabs(fretting_small(accuracy[i], per_ramp, 1) / reference - 1.0);
    printf("  accuracy %.3f: error %.3f %%\n", accuracy[i], 100.0 * error);
    CHECK(error <= 2.0 * accuracy[i], "accuracy %g: error %.3f %% is more than twice it", accuracy[i], 100.0 * error);
  }
}

int main(int argc, char **argv) {
  if (argc == 2 && strcmp(argv[1], "small") == 0) {
    small();
    if (failures == 0) printf("fig3_host.c: the accuracy honoured on a small fretting model (error <= 2 x accuracy)\n");
    return failures != 0;
  }
  if (argc != 1 && argc != 4) {
    fprintf(stderr, "usage: fig3_host [small | CYCLES ACCURACY STEPS_PER_CYCLE]\n");
    return 2;
  }
  int cycles = argc > 1 ? atoi(argv[1]) : 20, steps = argc > 1 ? atoi(argv[3]) : 20;
  if (cycles < 1 || steps < 2 || steps % 2) {
    fprintf(stderr, "fig3_host: CYCLES >= 1 and an even STEPS_PER_CYCLE >= 2\n");
    return 2;
  }
  RawModel m = export_punch(3);
  Result r = run(&m, cycles, argc > 1 ? atof(argv[2]) : -1.0, steps);
  free_raw(&m);
  if (argc == 1) {
    double error = r.worn / REFERENCE - 1.0;
    CHECK(fabs(error) <= 0.02, "worn volume %.5e is %.2f %% from the time-converged %.5e", r.worn, 100.0 * error,
          REFERENCE);
    if (failures == 0)
      printf("fig3_host.c: Fig. 3 through the C ABI, 20 cycles of 20 host steps: %+.2f %% from the time-converged "
             "worn volume\n", 100.0 * error);
  }
  return failures != 0;
}
