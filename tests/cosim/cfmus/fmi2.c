/* FMI 2.0 Model Exchange and Co-Simulation layer of the test FMUs. Functions the tests do
 * not need (FMU state, input derivatives) are generated as stubs
 * that log and return fmi2Error (see cfmu.py). */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"

#define M ((Inst *)c)

static fmi2Status with_sequence(fmi2Component c, const char *fn, int allowed) {
    if (!c) return fmi2Error;
    if (!((1 << M->mode) & allowed)) {
        log_msg(M, 3, "logStatusError", "%s: illegal call sequence", fn);
        return fmi2Error;
    }
    return fmi2OK;
}
#define ANY 0xff
#define REQUIRE(mask) do { if (with_sequence(c, __func__, (mask)) != fmi2OK) return fmi2Error; } while (0)
#define B(mode) (1 << (mode))

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    (void)resources; (void)visible;
    if (strcmp(guid, MODEL_GUID) != 0) {
        if (cb && cb->logger) cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                                         "wrong GUID %s, expected %s", guid, MODEL_GUID);
        return NULL;
    }
    Inst *m = calloc(1, sizeof(Inst));
    m->v = calloc(NV, sizeof(Value));
    m->name = strdup(name);
    m->env = cb ? cb->componentEnvironment : NULL;
    m->logger = cb ? (void *)cb->logger : NULL;
    m->fmi = 2;
    m->cs = type == fmi2CoSimulation;
    m->logging = logging;
    m->mode = MODE_INSTANTIATED;
    set_starts(m);
    return m;
}

void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    free_values(M);
    free(M->v);
    free((void *)M->name);
    free(M);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    (void)n; (void)cats;
    M->logging = on;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stop_defined, fmi2Real stop) {
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    REQUIRE(B(MODE_INSTANTIATED));
    M->time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    REQUIRE(B(MODE_INSTANTIATED));
    M->mode = MODE_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    REQUIRE(B(MODE_INIT));
    model_init(M);
    model_calc(M);
    M->mode = M->cs ? MODE_STEP : MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    REQUIRE(B(MODE_EVENT) | B(MODE_CONT) | B(MODE_STEP) | B(MODE_TERMINATED));
    M->mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    free_values(M);
    memset(M->v, 0, NV * sizeof(Value));
    M->mode = MODE_INSTANTIATED;
    M->terminate = M->cs_terminated = M->next_event_defined = false;
    M->time = 0;
    set_starts(M);
    return fmi2OK;
}

/* --- values ------------------------------------------------------------------------------ */
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    refresh(M);
    for (size_t i = 0; i < n; i++) {
        if (!check_vr(M, vr[i], T_F64, false, __func__)) return fmi2Error;
        value[i] = M->v[vr[i]].f64;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    for (size_t i = 0; i < n; i++) {
        if (!check_vr(M, vr[i], T_F64, true, __func__)) return fmi2Error;
        M->v[vr[i]].f64 = value[i];
    }
    return fmi2OK;
}

static bool integer_vr(Inst *m, unsigned vr, bool setting, const char *fn) {
    if (vr < NV && VARS[vr].type == T_ENUM) return check_vr(m, vr, T_ENUM, setting, fn);
    return check_vr(m, vr, T_I32, setting, fn);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    refresh(M);
    for (size_t i = 0; i < n; i++) {
        if (!integer_vr(M, vr[i], false, __func__)) return fmi2Error;
        value[i] = (fmi2Integer)M->v[vr[i]].i;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    for (size_t i = 0; i < n; i++) {
        if (!integer_vr(M, vr[i], true, __func__)) return fmi2Error;
        M->v[vr[i]].i = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    refresh(M);
    for (size_t i = 0; i < n; i++) {
        if (!check_vr(M, vr[i], T_BOOL, false, __func__)) return fmi2Error;
        value[i] = M->v[vr[i]].b ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    for (size_t i = 0; i < n; i++) {
        if (!check_vr(M, vr[i], T_BOOL, true, __func__)) return fmi2Error;
        M->v[vr[i]].b = value[i] != fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    refresh(M);
    for (size_t i = 0; i < n; i++) {
        if (!check_vr(M, vr[i], T_STR, false, __func__)) return fmi2Error;
        value[i] = M->v[vr[i]].s ? M->v[vr[i]].s : "";
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    for (size_t i = 0; i < n; i++) {
        if (!check_vr(M, vr[i], T_STR, true, __func__)) return fmi2Error;
        free(M->v[vr[i]].s);
        M->v[vr[i]].s = strdup(value[i] ? value[i] : "");
    }
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknown[], size_t nu,
                                        const fmi2ValueReference known[], size_t nk, const fmi2Real seed[],
                                        fmi2Real sensitivity[]) {
    REQUIRE(B(MODE_INIT) | B(MODE_EVENT) | B(MODE_CONT) | B(MODE_STEP));
    return directional_derivative(M, unknown, nu, known, nk, seed, sensitivity) ? fmi2OK : fmi2Error;
}

/* --- Model Exchange ---------------------------------------------------------------------- */
fmi2Status fmi2EnterEventMode(fmi2Component c) {
    REQUIRE(B(MODE_CONT) | B(MODE_EVENT));
    M->from_cont = M->mode == MODE_CONT;
    M->mode = MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    REQUIRE(B(MODE_EVENT));
    /* the first call after initialization or an event decides whether it was a time event */
    bool time_event = M->from_cont && M->next_event_defined && M->time >= M->next_event - 1e-13;
    bool state_event = M->from_cont && !time_event;
    M->from_cont = false;
    info->newDiscreteStatesNeeded = event_update(M, time_event, state_event);
    info->terminateSimulation = M->terminate;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = M->values_changed;
    info->nextEventTimeDefined = M->next_event_defined;
    info->nextEventTime = M->next_event;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    REQUIRE(B(MODE_EVENT));
    M->mode = MODE_CONT;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_set_prior, fmi2Boolean *enter_event,
                                       fmi2Boolean *terminate) {
    (void)no_set_prior;
    REQUIRE(B(MODE_CONT));
    refresh(M);
    *enter_event = model_step_completed(M) ? fmi2True : fmi2False;
    *terminate = M->terminate;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) {
    REQUIRE(B(MODE_EVENT) | B(MODE_CONT));
    M->time = t;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    REQUIRE(B(MODE_CONT) | B(MODE_EVENT));
    if (nx != NX) return fmi2Error;
    set_states(M, x);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    if (nx != NX) return fmi2Error;
    get_states(M, x);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    if (nx != NX) return fmi2Error;
    get_derivatives(M, dx);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    if (nz != NZ) return fmi2Error;
    refresh(M);
    model_indicators(M, z);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real nominal[], size_t nx) {
    for (size_t i = 0; i < nx; i++) nominal[i] = 1.0;
    return fmi2OK;
}

/* --- Co-Simulation ----------------------------------------------------------------------- */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set_prior) {
    (void)no_set_prior;
    REQUIRE(B(MODE_STEP));
    if (M->cs_terminated) {
        log_msg(M, 3, "logStatusError", "fmi2DoStep after the model asked to terminate at t = %g", M->time);
        return fmi2Error;
    }
    if (t != M->time && (t - M->time > 1e-12 || M->time - t > 1e-12)) {
        log_msg(M, 3, "logStatusError", "fmi2DoStep: communication point %g is not the FMU's time %g", t, M->time);
        return fmi2Error;
    }
    if (!cs_check_step(M, h)) return fmi2Error;
    M->time = t;
    if (cs_step(M, h) && M->cs_terminated) {
        log_msg(M, 1, "logEvents", "the model asked to terminate at t = %.17g", M->time);
        return fmi2Discard;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    if (s != fmi2Terminated) {
        log_msg(M, 3, "logStatusError", "fmi2GetBooleanStatus: only fmi2Terminated is supported");
        return fmi2Discard;
    }
    *value = M->cs_terminated;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = M->time;
    return fmi2OK;
}
