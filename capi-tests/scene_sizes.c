/* Every count of a scene file at 0, 1, 2^31, 2^32, 2^40 and 2^61 through
 * fretting_create_from_scene: a model is built or the scene is refused with a status,
 * a key and a message, never an abort, a panic (FRETTING_STATUS_INTERNAL) or a crash.
 * capi-tests/run.sh runs it under a 3 GB ulimit -v, so a size the memory checks let
 * through would abort it. */
#define _POSIX_C_SOURCE 200809L /* mkstemp, fdopen */
#include "common.h"

/* A small half-space scene and a small FE one, with "%s" where the count goes. */
static const char *half_space =
    "title = \"sizes\"\n[body]\nmodel = \"half-space\"\nyoung = 210e9\npoisson = 0.3\n"
    "[contact]\nregion = [[-1e-3, 1e-3], [-1e-3, 1e-3]]\nelements = [%s, %s]\n"
    "profile = { kind = \"sphere\", radius = 0.05 }\nmu = 0.3\nwear = 1e-12\n"
    "[solver]\nmax-iterations = %s\nmax-cuts = 2\n"
    "[[program]]\nkind = \"ramp\"\nincrements = %s\nindentation = 2e-6\n"
    "[[program]]\nkind = \"cycles\"\nrepeat = %s\nramps = [{ increments = 2, tangential = [1e-7, 0.0] }]\n"
    "[output]\nevery = %s\n";
static const char *fe =
    "title = \"sizes\"\n[body]\nyoung = 210e9\npoisson = 0.3\n"
    "mesh.x = { segments = [{ to = 1.0, elements = %s }] }\n"
    "mesh.y = { segments = [{ to = 1.0, elements = 2 }] }\n"
    "mesh.z = { segments = [{ to = 1.0, elements = 2 }] }\n"
    "supports = [{ face = \"zmin\", kind = \"fixed\" }]\n"
    "[contact]\nregion = [[0.0, 1.0], [0.0, 1.0]]\nprofile = { kind = \"flat\" }\nmu = 0.3\n"
    "[[program]]\nkind = \"ramp\"\nincrements = 1\nindentation = 1e-6\n";
static const char *rough =
    "title = \"sizes\"\n[body]\nmodel = \"half-space\"\nyoung = 210e9\npoisson = 0.3\n"
    "[contact]\nregion = [[0.0, 1e-3], [0.0, 1e-3]]\nelements = [4, 4]\n"
    "profile = { kind = \"self-affine\", hurst = 0.8, rms-height = 1e-7, q-low = 1e4, q-high = 1e5, seed = 1, "
    "samples = [%s, 8], spacing = [2.5e-4, 2.5e-4] }\nmu = 0.3\n"
    "[[program]]\nkind = \"ramp\"\nincrements = 1\nindentation = 1e-7\n";

/* Writes `text` to a file, builds the scene's model and checks the outcome. */
static void try_scene(const char *text, const char *what, const char *value) {
  char path[] = "/tmp/fretting-scene-sizes-XXXXXX";
  int fd = mkstemp(path);
  FILE *f = fdopen(fd, "w");
  fputs(text, f);
  fclose(f);
  FrettingSolver *h = NULL;
  FrettingStatus s = fretting_create_from_scene(path, NULL, &h);
  char msg[512] = "", key[256] = "";
  fretting_last_error_message(msg, sizeof msg);
  fretting_last_error_key(key, sizeof key);
  CHECK(s != FRETTING_STATUS_INTERNAL, "%s = %s: internal error (a panic): %s", what, value, msg);
  CHECK(s == FRETTING_STATUS_OK || (msg[0] && key[0]), "%s = %s: status %d without a message and key", what, value, (int)s);
  CHECK((s == FRETTING_STATUS_OK) == (h != NULL), "%s = %s: status %d with handle %p", what, value, (int)s, (void *)h);
  fretting_free(h);
  remove(path);
}

int main(void) {
  const char *values[6] = {"0", "1", "2147483648", "4294967296", "1099511627776", "2305843009213693952"};
  char text[4096];
  for (int k = 0; k < 6; k++) {
    const char *v = values[k];
    /* One count at a time, the others at small valid values. */
    const char *args[6][6] = {
        {v, "4", "60", "2", "2", "1"}, {"4", v, "60", "2", "2", "1"}, {"4", "4", v, "2", "2", "1"},
        {"4", "4", "60", v, "2", "1"}, {"4", "4", "60", "2", v, "1"}, {"4", "4", "60", "2", "2", v},
    };
    const char *names[6] = {"contact.elements[0]", "contact.elements[1]", "solver.max-iterations", "program[0].increments", "program[1].repeat", "output.every"};
    for (int a = 0; a < 6; a++) {
      snprintf(text, sizeof text, half_space, args[a][0], args[a][1], args[a][2], args[a][3], args[a][4], args[a][5]);
      try_scene(text, names[a], v);
    }
    snprintf(text, sizeof text, fe, v);
    try_scene(text, "mesh.x elements", v);
    snprintf(text, sizeof text, rough, v);
    try_scene(text, "profile.samples[0]", v);
  }
  printf("scene_sizes.c: %s\n", failures ? "FAILED" : "48 scenes with absurd counts built or refused, none crashed");
  return failures != 0;
}
