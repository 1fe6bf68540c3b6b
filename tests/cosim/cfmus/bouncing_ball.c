/* Bouncing ball: der(h) = v, der(v) = -g; at h = 0 with v < 0 the velocity is reinitialised to
 * -e v (a state event). Below v_min the ball comes to rest (no more events, no Zeno chatter).
 * After a bounce h = 0 exactly, so the indicator starts the next flight touching zero. */
#include "model.h"

void model_init(Inst *m) { (void)m; }

void model_calc(Inst *m) {
    bool rest = X(VR_resting).b;
    X(VR_der_h).f64 = rest ? 0.0 : X(VR_v).f64;
    X(VR_der_v).f64 = rest ? 0.0 : -X(VR_g).f64;
    X(VR_z).f64 = rest ? 1.0 : X(VR_h).f64;
}

void model_indicators(Inst *m, double z[]) { z[0] = X(VR_z).f64; }

bool model_event(Inst *m, bool time_event, bool state_event) {
    (void)time_event;
    if (!X(VR_resting).b && X(VR_v).f64 < 0 && (X(VR_h).f64 <= 0 || state_event)) {
        X(VR_h).f64 = 0.0;
        X(VR_v).f64 = -X(VR_e).f64 * X(VR_v).f64;
        X(VR_bounces).i += 1;
        if (X(VR_v).f64 < X(VR_v_min).f64) {
            X(VR_v).f64 = 0.0;
            X(VR_resting).b = true;
        }
        m->values_changed = true;
    }
    m->next_event_defined = false;
    return false;
}
