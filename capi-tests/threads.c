/* Two solvers stepped from two threads at once give the results of a sequential run
 * (the paper's first and third punches; argument "coarse" for a small mesh). */
#include <pthread.h>
#include "common.h"

typedef struct { int profile; const FrettingPunchMesh *mesh; double *p; int64_t n; int status; } Job;

static void *work(void *arg) {
  Job *j = arg;
  FrettingSolver *h = NULL;
  FrettingInfo info;
  j->status = fretting_create_punch(j->profile, j->mesh, 0.3, 1e-11, NULL, &h);
  for (int k = 1; k <= 20 && j->status == 0; k++) {
    j->status = fretting_set_foundation(h, 7e-5 * k / 20.0, 0.0, 0.0);
    if (j->status == 0) j->status = fretting_step(h, 1.0, NULL, 0);
  }
  if (j->status == 0) j->status = fretting_get_info(h, &info);
  if (j->status == 0) {
    j->n = info.n_contact;
    j->p = malloc(sizeof(double) * 3 * (size_t)j->n);
    j->status = fretting_get_state(h, j->n, j->p, NULL, NULL, NULL, NULL);
  }
  fretting_free(h);
  return NULL;
}

int main(int argc, char **argv) {
  const FrettingPunchMesh *mesh = punch_mesh(argc, argv);
  Job par[2] = {{1, mesh, NULL, 0, -1}, {3, mesh, NULL, 0, -1}}, seq[2] = {{1, mesh, NULL, 0, -1}, {3, mesh, NULL, 0, -1}};
  pthread_t t[2];
  for (int i = 0; i < 2; i++) pthread_create(&t[i], NULL, work, &par[i]);
  for (int i = 0; i < 2; i++) pthread_join(t[i], NULL);
  for (int i = 0; i < 2; i++) work(&seq[i]);
  for (int i = 0; i < 2; i++) {
    CHECK(par[i].status == 0 && seq[i].status == 0, "status %d %d", par[i].status, seq[i].status);
    CHECK(par[i].n == seq[i].n && par[i].n > 0, "node counts %lld %lld", (long long)par[i].n, (long long)seq[i].n);
    if (par[i].p && seq[i].p && par[i].n == seq[i].n)
      CHECK(memcmp(par[i].p, seq[i].p, sizeof(double) * 3 * (size_t)par[i].n) == 0, "threaded run %d differs", i);
    free(par[i].p);
    free(seq[i].p);
  }
  printf("threads.c: two concurrent solvers %s\n", failures ? "FAILED" : "match the sequential runs");
  return failures != 0;
}
