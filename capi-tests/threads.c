/* Two solvers stepped from two threads at once give the results of a sequential run. */
#include <pthread.h>
#include "common.h"

typedef struct { int profile; double p[3 * 121]; int status; } Job;

static void *work(void *arg) {
  Job *j = arg;
  FrettingSolver *h = NULL;
  j->status = fretting_create_paper_punch(j->profile, 0.3, 1e-11, NULL, &h);
  for (int k = 1; k <= 20 && j->status == 0; k++) {
    j->status = fretting_set_foundation(h, 7e-5 * k / 20.0, 0.0, 0.0);
    if (j->status == 0) j->status = fretting_step(h, 1.0, NULL, 0);
  }
  if (j->status == 0) j->status = fretting_get_state(h, 121, j->p, NULL, NULL, NULL, NULL);
  fretting_free(h);
  return NULL;
}

int main(void) {
  Job par[2] = {{1, {0}, -1}, {3, {0}, -1}}, seq[2] = {{1, {0}, -1}, {3, {0}, -1}};
  pthread_t t[2];
  for (int i = 0; i < 2; i++) pthread_create(&t[i], NULL, work, &par[i]);
  for (int i = 0; i < 2; i++) pthread_join(t[i], NULL);
  for (int i = 0; i < 2; i++) work(&seq[i]);
  for (int i = 0; i < 2; i++) {
    CHECK(par[i].status == 0 && seq[i].status == 0, "status %d %d", par[i].status, seq[i].status);
    CHECK(memcmp(par[i].p, seq[i].p, sizeof par[i].p) == 0, "threaded run %d differs", i);
  }
  printf("threads.c: two concurrent solvers %s\n", failures ? "FAILED" : "match the sequential runs");
  return failures != 0;
}
