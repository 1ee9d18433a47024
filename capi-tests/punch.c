/* The paper's first punch built from raw data (K, contact DOFs, frames, gaps and
 * weights exported by the library, as a legacy FE code would pass its own) and
 * stepped through its load program (40 increments to 0.07 mm, mu = 0.3,
 * k = 1e-11); compared with the library's built-in punch to 1e-12 relative. */
#include "common.h"

int main(void) {
  RawModel m = export_punch(1);
  /* One increment per call with the paper's entry and rule: the identities below are a
   * backward-Euler step's. */
  FrettingOptions opts = paper_steps();
  opts.tolerance = 1e-13;
  FrettingSolver *raw = NULL, *ref = NULL;
  OK(fretting_create(m.n_dofs, m.row_ptr, m.col_idx, m.values, 0, 0, m.n_contact, m.node_dofs, m.frames, m.gaps,
                     m.weights, 0.3, 1e-11, &opts, &raw));
  OK(fretting_create_punch(1, NULL, 0.3, 1e-11, &opts, &ref));
  size_t nc = (size_t)m.n_contact;
  double *pa = malloc(sizeof(double) * 3 * nc), *pb = malloc(sizeof(double) * 3 * nc);
  double *wa = malloc(sizeof(double) * nc), *wb = malloc(sizeof(double) * nc);
  double *p_prev = calloc(3 * nc, sizeof(double)), *w_prev = calloc(nc, sizeof(double));
  double *slip = malloc(sizeof(double) * 2 * nc);
  double worst = 0.0, worn = 0.0, entry_total = 0.0, excess_total = 0.0;
  FrettingInfo info;
  for (int k = 1; k <= 40; k++) {
    double d = 7e-5 * k / 40.0;
    OK(fretting_set_foundation(raw, d, 0.0, 0.0));
    OK(fretting_set_foundation(ref, d, 0.0, 0.0));
    OK(fretting_step(raw, 1.0, NULL, 0));
    OK(fretting_step(ref, 1.0, NULL, 0));
    OK(fretting_get_state(raw, m.n_contact, pa, NULL, NULL, wa, NULL));
    OK(fretting_get_state(ref, m.n_contact, pb, NULL, NULL, wb, NULL));
    double e = max_rel_diff(pa, pb, 3 * nc);
    if (e > worst) worst = e;
    CHECK(max_rel_diff(wa, wb, nc) <= 1e-10, "wear differs at increment %d", k);
    /* The increment's wear and its time-error terms against their definitions at the
     * states before and after (P_n, wear gaps, slips; kappa = k / I_i). */
    OK(fretting_get_state(raw, m.n_contact, NULL, NULL, slip, NULL, NULL));
    OK(fretting_get_info(raw, &info));
    double entry = 0.0, excess = 0.0;
    for (size_t i = 0; i < nc; i++) {
      double p0 = p_prev[3 * i], p1 = pa[3 * i], dw = wa[i] - w_prev[i], wi = m.weights[i];
      if (p0 <= 0.0) entry += wi * dw;
      if (p1 > 0.0) excess += wi * dw * (p1 - fmax(p0, 0.0)) / (2.0 * p1);
      else if (p0 > 0.0) excess -= 0.5 * 1e-11 * p0 * hypot(slip[2 * i], slip[2 * i + 1]);
      p_prev[3 * i] = p1;
      w_prev[i] = wa[i];
    }
    worn += info.worn_volume_step;
    entry_total += entry;
    excess_total += excess;
    double scale = 1e-12 * info.worn_volume + 1e-300;
    CHECK(fabs(info.entry_worn_volume_step - entry) <= scale && fabs(info.wear_rule_excess_step - excess) <= scale,
          "increment %d: entry wear %.6e (from the states %.6e), rule excess %.6e (%.6e)", k,
          info.entry_worn_volume_step, entry, info.wear_rule_excess_step, excess);
  }
  printf("punch.c: force %.6e N, p_max %.4e Pa, worn volume %.4e m^3 (contact entry %.1f %%, the rule's excess %.1f "
         "%%), worst |dP|/|P| %.2e\n", info.force[0], info.max_pressure, info.worn_volume, 100.0 * entry_total / worn,
         100.0 * excess_total / worn, worst);
  CHECK(worst <= 1e-12, "raw and built-in solvers differ by %.3e", worst);
  /* The punch's frames are one flat frame (n, t, o) = (z, x, y): the global resultant is
     the frame sums reordered (to round-off of the sums). */
  double fscale = 1e-13 * fabs(info.force[0]);
  CHECK(fabs(info.force_global[0] - info.force[1]) <= fscale && fabs(info.force_global[1] - info.force[2]) <= fscale &&
            fabs(info.force_global[2] - info.force[0]) <= fscale,
        "global resultant (%.9e, %.9e, %.9e) against the frame sums (%.9e, %.9e, %.9e)", info.force_global[0],
        info.force_global[1], info.force_global[2], info.force[0], info.force[1], info.force[2]);
  CHECK(fabs(worn - info.worn_volume) <= 1e-12 * info.worn_volume, "the increments wore %.15e, the state %.15e", worn,
        info.worn_volume);
  CHECK(info.increments == 40 && info.n_stick > 0 && info.n_slip > 0, "stick %lld slip %lld", (long long)info.n_stick,
        (long long)info.n_slip);
  /* The full displacement field on request: the centre node moves down by 0.07 mm. */
  double *u = malloc(sizeof(double) * (size_t)m.n_dofs);
  OK(fretting_get_displacement(raw, NULL, u, m.n_dofs));
  CHECK(fabs(u[m.node_dofs[2]] + 7e-5) < 1e-12, "u_z at the centre %.6e", u[m.node_dofs[2]]);
  fretting_free(raw);
  fretting_free(ref);
  free(pa); free(pb); free(wa); free(wb); free(u);
  free(p_prev); free(w_prev); free(slip);
  free_raw(&m);
  return failures != 0;
}
