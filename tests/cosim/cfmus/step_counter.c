/* StepCounter: x integrates 1 and the model counts the completedIntegratorStep calls (`calls`,
 * time of the last one in `last_call`). At the first completed step at or after each multiple of
 * `period` it requests a step event, which samples x into `sampled` and counts `events`; it
 * asks to terminate (through completedIntegratorStep) once `events` reaches `max_events` > 0. */
#include "model.h"

static bool requested;  /* tests instantiate one counter per process at a time */

void model_init(Inst *m) { requested = false; (void)m; }

void model_calc(Inst *m) { X(VR_der_x).f64 = 1.0; }

void model_indicators(Inst *m, double z[]) { (void)m; (void)z; }

bool model_step_completed(Inst *m) {
    X(VR_calls).i += 1;
    X(VR_last_call).f64 = m->time;
    int max = (int)X(VR_max_events).i;
    if (max > 0 && X(VR_events).i >= max) m->terminate = true;
    requested = m->time >= (X(VR_events).i + 1) * X(VR_period).f64 - 1e-12;
    return requested;
}

bool model_event(Inst *m, bool time_event, bool state_event) {
    (void)time_event; (void)state_event;
    if (requested) {
        X(VR_events).i += 1;
        X(VR_sampled).f64 = X(VR_x).f64;
        requested = false;
    }
    return false;
}
