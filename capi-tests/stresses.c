/* The stresses below the surface through the C ABI (fretting_get_stresses), on the box of
 * a scene's [output.stresses]:
 * - a frictionless sphere (R = 100 m) pressed 0.07 mm into a steel half-space (quarter
 *   model, 24 x 24 nodes on 0.1 m, 20 per contact radius): on the surface each node's
 *   sigma_zz is minus its pressure (the closed form of its cell's uniform traction, to
 *   round-off); on the axis sigma_zz against Hertz's -p0 / (1 + z^2/a^2) (Johnson eq.
 *   3.45, a and p0 of the solved force) within 1e-3 p0 (measured 1.3e-4: the discrete
 *   pressure's error; Hertz's exact pressure on a 16-per-radius grid gives 5.2e-4 in the
 *   library's unit test), and the largest shear (sigma_zz - sigma_rr) / 2 0.31 p0 at
 *   0.48 a within 0.005 p0 (Johnson's two figures are rounded) and one layer;
 * - an FE block (quarter, 0.1 m, rollers on x = 0, y = 0, z = 0) pressed by a rigid
 *   flat on its top and squeezed by a pattern pressure Q on x = 0.1 m, frictionless: a
 *   uniform stress that trilinear elements give exactly, sigma_xx = -Q and
 *   sigma_zz = -E d / h - nu Q at every point of the box, the others zero, within 1e-9
 *   of the stress (the augmented Lagrangian meets the approach exactly: measured 3e-15);
 * - bad input: a NULL count, a small buffer (the count returned, nothing written), the
 *   wrong number of amplitudes, a NaN amplitude, a scene without the table, the punch and
 *   a host's own K, each refused by name. */
#include "common.h"

/* The half-space scene on `n` x `n` elements with `layers` layers to 0.2 m. */
static const char *HALF_SPACE =
    "title = \"Hertz through the C ABI\"\n"
    "[body]\nmodel = \"half-space\"\nyoung = 210e9\npoisson = 0.3\nsymmetry = [\"xmin\", \"ymin\"]\n"
    "[contact]\nregion = [[0.0, 0.1], [0.0, 0.1]]\nelements = [%d, %d]\n"
    "profile = { kind = \"sphere\", radius = 100.0 }\nmu = 0.0\nwear = 0.0\n"
    "[[program]]\nkind = \"ramp\"\nincrements = 1\nindentation = 7e-5\n"
    "[output.stresses]\ndepth = 0.2\nlayers = %d\nx = [0.0, 0.0]\ny = [0.0, 0.1]\n";

static const char *BLOCK =
    "title = \"a squeezed block through the C ABI\"\n"
    "[body]\nyoung = 210e9\npoisson = 0.3\n"
    "mesh.x = { segments = [{ to = 0.1, elements = 4 }] }\n"
    "mesh.y = { segments = [{ to = 0.1, elements = 4 }] }\n"
    "mesh.z = { segments = [{ to = 0.1, elements = 4 }] }\n"
    "supports = [{ face = \"xmin\", kind = \"symmetry\" }, { face = \"ymin\", kind = \"symmetry\" }, "
    "{ face = \"zmin\", kind = \"symmetry\" }]\n"
    "loads = [{ name = \"Q\", faces = [\"xmax\"], pressure = 1.0 }]\n"
    "[contact]\nface = \"zmax\"\nregion = [[0.0, 0.1], [0.0, 0.1]]\nprofile = { kind = \"flat\" }\nmu = 0.0\nwear = 0.0\n"
    "[solver]\npenalty = { per-weight = 1e16 }\n"
    "[[program]]\nkind = \"ramp\"\nincrements = 1\nindentation = 1e-5\n"
    "[output.stresses]\ndepth = 0.1\n";

static void write_scene(const char *path, const char *text, int n, int layers) {
  FILE *f = fopen(path, "w");
  fprintf(f, text, n, n, layers);
  fclose(f);
}

/* The box's stresses: the count asked first, then the buffers filled. */
static int64_t stresses(FrettingSolver *h, const double *a, int64_t n_a, double **points, double **stress) {
  int64_t n = 0;
  expect_error(fretting_get_stresses(h, a, n_a, &n, NULL, NULL), FRETTING_STATUS_BUFFER_TOO_SMALL, "n_points", "the count");
  CHECK(n > 0, "the box has %lld points", (long long)n);
  *points = malloc(3 * n * sizeof(double));
  *stress = malloc(6 * n * sizeof(double));
  OK(fretting_get_stresses(h, a, n_a, &n, *points, *stress));
  return n;
}

/* On `n` x `n` elements; Hertz's figures are checked at n = 24. */
static void hertz(int n_elements) {
  const char *path = "target/capi-tests/stress_hertz.toml";
  write_scene(path, HALF_SPACE, n_elements, n_elements == 24 ? 81 : 5);
  FrettingSolver *h = NULL;
  OK(fretting_create_from_scene(path, NULL, &h));
  OK(fretting_set_foundation(h, 7e-5, 0, 0));
  OK(fretting_step(h, 1.0, NULL, 0));
  FrettingInfo info;
  OK(fretting_get_info(h, &info));
  double *points, *stress;
  int64_t n = stresses(h, NULL, 0, &points, &stress);
  /* Hertz of the solved force: E* = E / (1 - nu^2), a^3 = 3 P R / (4 E*). */
  double e_star = 210e9 / (1 - 0.09), load = 4 * info.force[0];
  double a = cbrt(3 * load * 100.0 / (4 * e_star)), p0 = 3 * load / (2 * 3.14159265358979323846 * a * a);
  /* The surface: sigma_zz = -pressure of the node under each point (the first layer). */
  int64_t nc = info.n_contact;
  double *pressure = malloc(nc * sizeof(double));
  OK(fretting_get_state(h, nc, NULL, pressure, NULL, NULL, NULL));
  double surface = 0, axis = 0, tau = 0, at = 0;
  int on_surface = 0;
  for (int64_t k = 0; k < n; k++) {
    double x = points[3 * k], y = points[3 * k + 1], z = points[3 * k + 2];
    if (z == 0) {
      /* Node (0, j) of the quarter grid: nodes at y = j h, h = 0.1 / n. */
      int64_t j = llround(y / (0.1 / n_elements));
      surface = fmax(surface, fabs(stress[6 * k + 2] + pressure[(n_elements + 1) * j]));
      on_surface++;
    }
    if (x == 0 && y == 0) {
      axis = fmax(axis, fabs(stress[6 * k + 2] + p0 / (1 + z * z / (a * a))));
      double shear = (stress[6 * k] - stress[6 * k + 2]) / 2;
      if (shear > tau) tau = shear, at = z;
    }
  }
  CHECK(on_surface == n_elements + 1, "%d surface points on x = 0", on_surface);
  CHECK(surface <= 1e-9 * p0, "surface sigma_zz against the pressure: %.3e p0", surface / p0);
  if (n_elements == 24) {
    CHECK(axis <= 1e-3 * p0, "axis sigma_zz against Hertz: %.3e p0", axis / p0);
    CHECK(fabs(tau / p0 - 0.31) <= 5e-3 && fabs(at / a - 0.48) <= 0.0025 / a + 0.01, "largest shear %.4f p0 at %.3f a", tau / p0,
          at / a);
  }
  printf("half-space: surface %.1e p0, axis %.2e p0 against Hertz, largest shear %.4f p0 at %.3f a (a = %.4f m)\n", surface / p0,
         axis / p0, tau / p0, at / a, a);

  /* Bad input; the state and the count untouched by each. */
  int64_t small = 3;
  expect_error(fretting_get_stresses(h, NULL, 0, NULL, points, stress), FRETTING_STATUS_NULL_POINTER, "n_points", "NULL count");
  double before = stress[0];
  expect_error(fretting_get_stresses(h, NULL, 0, &small, points, stress), FRETTING_STATUS_BUFFER_TOO_SMALL, "n_points",
               "small buffer");
  CHECK(small == n && stress[0] == before, "a small buffer: count %lld (want %lld), written", (long long)small, (long long)n);
  double one = 1;
  expect_error(fretting_get_stresses(h, &one, 1, &small, points, stress), FRETTING_STATUS_INVALID_ARGUMENT, "n_amplitudes",
               "an amplitude for a model without patterns");
  expect_error(fretting_get_stresses(h, NULL, 0, &small, NULL, stress), FRETTING_STATUS_NULL_POINTER, "points", "NULL points");
  expect_error(fretting_get_stresses(NULL, NULL, 0, &small, points, stress), FRETTING_STATUS_NULL_POINTER, "solver",
               "NULL handle");
  free(points), free(stress), free(pressure);
  fretting_free(h);
}

static void block(void) {
  const char *path = "target/capi-tests/stress_block.toml";
  write_scene(path, BLOCK, 0, 0);
  FrettingSolver *h = NULL;
  OK(fretting_create_from_scene(path, NULL, &h));
  double d = 1e-5, q = 2e6, e = 210e9, nu = 0.3;
  OK(fretting_set_foundation(h, d, 0, 0));
  OK(fretting_step_loads(h, 1.0, &q, 1));
  double *points, *stress;
  int64_t n = stresses(h, &q, 1, &points, &stress);
  CHECK(n == 125, "the box has %lld points, the block's 5 x 5 x 5 nodes", (long long)n);
  double want[6] = {-q, 0, -e * d / 0.1 - nu * q, 0, 0, 0}, worst = 0;
  for (int64_t k = 0; k < 6 * n; k++) worst = fmax(worst, fabs(stress[k] - want[k % 6]));
  CHECK(worst <= 1e-9 * fabs(want[2]), "uniform stress off by %.3e of sigma_zz", worst / fabs(want[2]));
  printf("FE block: uniform sigma_xx = -Q, sigma_zz = -E d / h - nu Q within %.1e\n", worst / fabs(want[2]));
  double nan = NAN;
  int64_t cap = n;
  expect_error(fretting_get_stresses(h, &nan, 1, &cap, points, stress), FRETTING_STATUS_NON_FINITE, "a[0]", "NaN amplitude");
  expect_error(fretting_get_stresses(h, NULL, 0, &cap, points, stress), FRETTING_STATUS_INVALID_ARGUMENT, "n_amplitudes",
               "no amplitude for the block's pattern");
  free(points), free(stress);
  fretting_free(h);
}

static void refusals(void) {
  int64_t n = 0;
  FrettingSolver *h = NULL;
  OK(fretting_create_from_scene("examples/scenes/halfspace_hertz.toml", NULL, &h));
  expect_error(fretting_get_stresses(h, NULL, 0, &n, NULL, NULL), FRETTING_STATUS_INVALID_ARGUMENT, "output.stresses",
               "a scene without the table");
  fretting_free(h);
  static const FrettingPunchMesh coarse = {1.0, 4, 4, 6};
  OK(fretting_create_punch(1, &coarse, 0.3, 0, NULL, &h));
  expect_error(fretting_get_stresses(h, NULL, 0, &n, NULL, NULL), FRETTING_STATUS_INVALID_ARGUMENT, "output.stresses",
               "the punch");
  fretting_free(h);
  RawModel m = export_punch_on(1, &coarse);
  OK(fretting_create(m.n_dofs, m.row_ptr, m.col_idx, m.values, 0, 0, m.n_contact, m.node_dofs, m.frames, m.gaps, m.weights, 0.3,
                     0.0, NULL, &h));
  expect_error(fretting_get_stresses(h, NULL, 0, &n, NULL, NULL), FRETTING_STATUS_INVALID_ARGUMENT, "output.stresses",
               "a host's own K");
  fretting_free(h);
  free_raw(&m);
}

/* argv[1] == "short": the half-space on 4 x 4 elements, Hertz's figures unchecked
 * (memcheck is ~100x slower). */
int main(int argc, char **argv) {
  hertz(argc > 1 && strcmp(argv[1], "short") == 0 ? 4 : 24);
  block();
  refusals();
  if (failures == 0) printf("stresses.c: the box's stresses against Hertz and a uniform FE stress, bad input refused\n");
  return failures != 0;
}
