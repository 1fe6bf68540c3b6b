/* Gain: y = k3 u^3 + k u + c + s t, a direct feedthrough (two of them in a cycle make an
 * algebraic loop; k3 != 0 makes it nonlinear), with its partial derivative dy/du. */
#include "model.h"

void model_init(Inst *m) { (void)m; }

void model_calc(Inst *m) {
    double u = X(VR_u).f64;
    X(VR_y).f64 = X(VR_k3).f64 * u * u * u + X(VR_k).f64 * u + X(VR_c).f64 + X(VR_s).f64 * m->time;
}

void model_indicators(Inst *m, double z[]) { (void)m; (void)z; }

bool model_event(Inst *m, bool time_event, bool state_event) {
    (void)m; (void)time_event; (void)state_event;
    return false;
}

bool model_partial(Inst *m, unsigned unknown, unsigned known, double *d) {
    if (unknown != VR_y || known != VR_u) return false;
    double u = X(VR_u).f64;
    *d = 3.0 * X(VR_k3).f64 * u * u + X(VR_k).f64;
    return true;
}
