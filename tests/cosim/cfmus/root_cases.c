/* RootCases: x' = x from x(0) = 1 (x = e^t) and five event indicators for the root finders:
 * z0 = a - x (one crossing, at ln a); z1 = b - x and z2 = 2 (b - x) (two at once, at ln b);
 * z3 = max(0, c - x) (touches zero at ln c and stays there); z4 = -1 at exactly t = t_glitch,
 * else 1 (a sign change seen only at that instant: it vanishes on refinement, and leaving it
 * is a second event). At each state event the model counts, per indicator, the changes of its
 * relation z > 0 since the last event and records their time. */
#include "model.h"

static bool pos[NZ];  /* z > 0 after the last event; tests instantiate one model at a time */

void model_calc(Inst *m) { X(VR_der_x).f64 = X(VR_x).f64; }

void model_indicators(Inst *m, double z[]) {
    double x = X(VR_x).f64, b = X(VR_b).f64;
    z[0] = X(VR_a).f64 - x;
    z[1] = b - x;
    z[2] = 2.0 * (b - x);
    z[3] = X(VR_c).f64 - x > 0 ? X(VR_c).f64 - x : 0.0;
    z[4] = m->time == X(VR_t_glitch).f64 ? -1.0 : 1.0;
}

void model_init(Inst *m) {
    double z[NZ];
    model_indicators(m, z);
    for (int i = 0; i < NZ; i++) pos[i] = z[i] > 0;
}

bool model_event(Inst *m, bool time_event, bool state_event) {
    static const unsigned count[NZ] = {VR_n0, VR_n1, VR_n2, VR_n3, VR_n4};
    static const unsigned when[NZ] = {VR_t0, VR_t1, VR_t2, VR_t3, VR_t4};
    double z[NZ];
    (void)time_event;
    m->next_event_defined = false;
    if (!state_event) return false;
    model_indicators(m, z);
    for (int i = 0; i < NZ; i++) {
        if ((z[i] > 0) != pos[i]) {
            pos[i] = z[i] > 0;
            X(count[i]).i += 1;
            X(when[i]).f64 = m->time;
        }
    }
    return false;
}
