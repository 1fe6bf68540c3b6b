/* Indicators: x integrates 1 (x = t) and three event indicators cross once each,
 * z_a = a - x, z_b = b - x and z_c = max(0, c - x) (which reaches zero at c and stays there: the
 * relation z > 0 changes without a sign change). Each event counts, per indicator whose relation
 * changed since the last event, n_i and records its time t_i. */
#include "model.h"

static bool above[3];  /* z_i > 0 at the last event (tests instantiate one per process at a time) */

static void indicators(Inst *m, double z[3]) {
    double x = X(VR_x).f64;
    z[0] = X(VR_a).f64 - x;
    z[1] = X(VR_b).f64 - x;
    z[2] = X(VR_c).f64 - x > 0 ? X(VR_c).f64 - x : 0.0;
}

void model_init(Inst *m) {
    double z[3];
    indicators(m, z);
    for (int i = 0; i < 3; i++) above[i] = z[i] > 0;
}

void model_calc(Inst *m) {
    double z[3];
    indicators(m, z);
    X(VR_der_x).f64 = 1.0;
    X(VR_z_a).f64 = z[0];
    X(VR_z_b).f64 = z[1];
    X(VR_z_c).f64 = z[2];
}

void model_indicators(Inst *m, double z[]) { indicators(m, z); }

bool model_event(Inst *m, bool time_event, bool state_event) {
    (void)time_event; (void)state_event;
    static const unsigned n_vr[3] = {VR_n_a, VR_n_b, VR_n_c}, t_vr[3] = {VR_t_a, VR_t_b, VR_t_c};
    double z[3];
    indicators(m, z);
    for (int i = 0; i < 3; i++) {
        if ((z[i] > 0) != above[i]) {
            X(n_vr[i]).i += 1;
            X(t_vr[i]).f64 = m->time;
            above[i] = z[i] > 0;
        }
    }
    return false;
}
