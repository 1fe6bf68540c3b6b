/* Gain: y = k u + c + s t, a direct feedthrough (two of them in a cycle make an algebraic loop). */
#include "model.h"

void model_init(Inst *m) { (void)m; }

void model_calc(Inst *m) { X(VR_y).f64 = X(VR_k).f64 * X(VR_u).f64 + X(VR_c).f64 + X(VR_s).f64 * m->time; }

void model_indicators(Inst *m, double z[]) { (void)m; (void)z; }

bool model_event(Inst *m, bool time_event, bool state_event) {
    (void)m; (void)time_event; (void)state_event;
    return false;
}
