/* StepTally: x' = 1; completedIntegratorStep counts the integrator's steps, asks for event mode
 * at every `every`-th of them (the event iteration counts those step events) and for termination
 * at the first step that ends at or after t_stop. */
#include "model.h"

void model_init(Inst *m) { (void)m; }

void model_calc(Inst *m) { X(VR_der_x).f64 = 1.0; }

void model_indicators(Inst *m, double z[]) { (void)m; (void)z; }

bool model_step_completed(Inst *m) {
    X(VR_steps).i += 1;
    if (m->time >= X(VR_t_stop).f64) m->terminate = true;
    return X(VR_steps).i % X(VR_every).i == 0;
}

bool model_event(Inst *m, bool time_event, bool state_event) {
    (void)time_event;
    if (state_event) X(VR_step_events).i += 1;  /* no indicators: entered from a step event */
    m->next_event_defined = false;
    return false;
}
