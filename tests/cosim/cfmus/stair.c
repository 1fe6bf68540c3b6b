/* Stair: a counter that steps by one at the time events t = period, 2 period, ...; x integrates
 * it (der(x) = counter). Each event takes two iterations (the counter first, then `even`), and
 * the model asks to terminate when the counter reaches max_count. */
#include "model.h"

static bool pending;  /* tests instantiate one stair per process at a time */

void model_init(Inst *m) {
    m->next_event_defined = true;
    m->next_event = m->time + X(VR_period).f64;
    pending = false;
}

void model_calc(Inst *m) { X(VR_der_x).f64 = (double)X(VR_counter).i; }

void model_indicators(Inst *m, double z[]) { (void)m; (void)z; }

bool model_event(Inst *m, bool time_event, bool state_event) {
    (void)state_event;
    if (pending) {
        X(VR_even).b = X(VR_counter).i % 2 == 0;
        pending = false;
        return false;
    }
    if (time_event) {
        X(VR_counter).i += 1;
        m->next_event = X(VR_counter).i * X(VR_period).f64;
        if (X(VR_counter).i >= X(VR_max_count).i) m->terminate = true;
        pending = true;
        return true;
    }
    return false;
}
