/* Save mid-run, run on, restore, run on again: bit-identical results (the paper's
 * third punch; argument "coarse" for a small mesh). */
#include "common.h"

static void run(FrettingSolver *h, int from, int to, double *p, size_t n) {
  for (int k = from; k <= to; k++) {
    OK(fretting_set_foundation(h, 7e-5 * (k % 20 < 10 ? k % 20 : 20 - k % 20) / 10.0, 0.0, 0.0));
    OK(fretting_step(h, 0.05, NULL, 0));
  }
  OK(fretting_get_state(h, (int64_t)n, p, NULL, NULL, NULL, NULL));
}

int main(int argc, char **argv) {
  FrettingSolver *h = NULL;
  OK(fretting_create_punch(3, punch_mesh(argc, argv), 0.3, 1e-8, NULL, &h));
  FrettingInfo info;
  OK(fretting_get_info(h, &info));
  size_t nc = (size_t)info.n_contact;
  double *a = malloc(sizeof(double) * 3 * nc), *b = malloc(sizeof(double) * 3 * nc);
  run(h, 1, 15, a, nc);
  size_t size;
  OK(fretting_checkpoint_size(h, &size));
  unsigned char *buf = malloc(size);
  OK(fretting_checkpoint_save(h, buf, size));
  run(h, 16, 30, a, nc);
  OK(fretting_checkpoint_restore(h, buf, size));
  run(h, 16, 30, b, nc);
  CHECK(memcmp(a, b, sizeof(double) * 3 * nc) == 0, "continuation after restore differs");
  OK(fretting_get_info(h, &info));
  CHECK(info.increments == 30 && info.worn_volume > 0.0, "increments %lld", (long long)info.increments);
  printf("checkpoint.c: %zu-byte checkpoint, bit-identical continuation %s\n", size, failures ? "FAILED" : "ok");
  fretting_free(h);
  free(a); free(b); free(buf);
  return failures != 0;
}
