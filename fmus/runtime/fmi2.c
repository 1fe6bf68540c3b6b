/* FMI 2.0 layer (Model Exchange and Co-Simulation) over the shared runtime. */
#include "fmi2Functions.h"
#include "runtime.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    Instance *rt;
    fmi2CallbackFunctions cb;
    char name[256];
} Fmi2;

/* The message goes as the format string itself, with '%' doubled, so importers that do not
 * expand printf arguments (ctypes callbacks without a C proxy) still read the full text. */
static void log_fmi2(void *env, int status, const char *category, const char *message) {
    Fmi2 *f = env;
    char escaped[4096];
    size_t i = 0;
    for (; *message && i + 2 < sizeof escaped; message++) {
        if (*message == '%') escaped[i++] = '%';
        escaped[i++] = *message;
    }
    escaped[i] = 0;
    if (f->cb.logger) f->cb.logger(f->cb.componentEnvironment, f->name, (fmi2Status)status, category, escaped);
}

#define C2(c) ((Fmi2 *)(c))
#define RT(c) (C2(c)->rt)
#define GUARD(fn, states) \
    if (!c) return fmi2Error; \
    if (!rt_allowed(RT(c), fn, states)) return fmi2Error;

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    (void)n; (void)cats;
    GUARD("fmi2SetDebugLogging", ST_ANY)
    rt_set_logging(RT(c), on);
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    Fmi2 *f;
    (void)location; (void)visible;
    if (!cb || !cb->logger) return NULL;
    if (!guid || strcmp(guid, MODEL.token) != 0) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "GUID mismatch: expected %s, got %s", MODEL.token, guid ? guid : "(null)");
        return NULL;
    }
    f = calloc(1, sizeof *f);
    if (!f) return NULL;
    f->cb = *cb;
    snprintf(f->name, sizeof f->name, "%s", name ? name : "");
    f->rt = rt_instantiate(name, type == fmi2CoSimulation, log_fmi2, f, logging);
    if (!f->rt) { free(f); return NULL; }
    return f;
}

void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    rt_free(RT(c));
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDefined, fmi2Real stop) {
    GUARD("fmi2SetupExperiment", ST_INSTANTIATED)
    return (fmi2Status)rt_setup(RT(c), tolDefined, tol, start, stopDefined, stop);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    GUARD("fmi2EnterInitializationMode", ST_INSTANTIATED)
    return (fmi2Status)rt_enter_init(RT(c));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    GUARD("fmi2ExitInitializationMode", ST_INIT)
    return (fmi2Status)rt_exit_init(RT(c));
}

fmi2Status fmi2Terminate(fmi2Component c) {
    GUARD("fmi2Terminate", ST_EVENT | ST_CONT | ST_STEP | ST_ERROR)
    if (rt_state(RT(c)) == ST_ERROR) { rt_set_state(RT(c), ST_TERMINATED); return fmi2OK; }
    return (fmi2Status)rt_terminate(RT(c));
}

fmi2Status fmi2Reset(fmi2Component c) {
    GUARD("fmi2Reset", ST_ANY)
    return (fmi2Status)rt_reset(RT(c));
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    GUARD("fmi2GetReal", ST_ANY & ~ST_ERROR)
    return (fmi2Status)rt_get(RT(c), vr, n, value);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    GUARD("fmi2SetReal", ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_CONT | ST_STEP)
    return (fmi2Status)rt_set(RT(c), vr, n, value, RT_REAL);
}

/* Integer and Boolean variables: discrete ones computed by the model, parameters settable before
 * initialization ends (rt_set checks which); all held as doubles in the value array. */
#define GET_AS(fn, T, convert)                                                                 \
    fmi2Status fn(fmi2Component c, const fmi2ValueReference vr[], size_t n, T value[]) {     \
        double buf[64];                                                                        \
        size_t i, k;                                                                           \
        int status = fmi2OK;                                                                   \
        GUARD(#fn, ST_ANY & ~ST_ERROR)                                                         \
        for (k = 0; k < n && status == fmi2OK; k += 64) {                                      \
            size_t m = n - k < 64 ? n - k : 64;                                                \
            status = rt_get(RT(c), vr + k, m, buf);                                            \
            for (i = 0; i < m; i++) value[k + i] = convert(buf[i]);                            \
        }                                                                                      \
        return (fmi2Status)status;                                                             \
    }
#define AS_INT(x) ((fmi2Integer)(x))
#define AS_BOOL(x) ((x) != 0 ? fmi2True : fmi2False)
GET_AS(fmi2GetInteger, fmi2Integer, AS_INT)
GET_AS(fmi2GetBoolean, fmi2Boolean, AS_BOOL)

#define SET_AS(fn, T, convert, type)                                                           \
    fmi2Status fn(fmi2Component c, const fmi2ValueReference vr[], size_t n, const T value[]) { \
        double buf[64];                                                                        \
        size_t i, k;                                                                           \
        int status = fmi2OK;                                                                   \
        GUARD(#fn, ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_CONT | ST_STEP)                   \
        for (k = 0; k < n && status == fmi2OK; k += 64) {                                      \
            size_t m = n - k < 64 ? n - k : 64;                                                \
            for (i = 0; i < m; i++) buf[i] = convert(value[k + i]);                            \
            status = rt_set(RT(c), vr + k, m, buf, type);                                      \
        }                                                                                      \
        return (fmi2Status)status;                                                             \
    }
#define FROM_INT(x) ((double)(x))
#define FROM_BOOL(x) ((x) ? 1.0 : 0.0)
SET_AS(fmi2SetInteger, fmi2Integer, FROM_INT, RT_INTEGER)
SET_AS(fmi2SetBoolean, fmi2Boolean, FROM_BOOL, RT_BOOLEAN)

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    GUARD("fmi2GetString", ST_ANY & ~ST_ERROR)
    return (fmi2Status)rt_get_strings(RT(c), vr, n, value);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    GUARD("fmi2SetString", ST_INSTANTIATED | ST_INIT)
    return (fmi2Status)rt_set_strings(RT(c), vr, n, value);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    GUARD("fmi2GetFMUstate", ST_ANY & ~ST_ERROR)
    *state = rt_get_fmu_state(RT(c));
    return *state ? fmi2OK : fmi2Error;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    GUARD("fmi2SetFMUstate", ST_ANY & ~ST_ERROR)
    return (fmi2Status)rt_set_fmu_state(RT(c), state);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    if (!c || !state) return fmi2Error;
    rt_free_fmu_state(*state);
    *state = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state;
    if (!c) return fmi2Error;
    *size = rt_serialized_size(RT(c));
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    if (!c) return fmi2Error;
    return (fmi2Status)rt_serialize(RT(c), state, (char *)bytes, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    if (!c) return fmi2Error;
    *state = rt_deserialize(RT(c), (const char *)bytes, size);
    return *state ? fmi2OK : fmi2Error;
}

/* FMI 2 names the unknowns vUnknown_ref (here u) and the knowns vKnown_ref (here z). */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknown[], size_t nUnknown,
                                        const fmi2ValueReference known[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    GUARD("fmi2GetDirectionalDerivative", ST_INIT | ST_EVENT | ST_CONT | ST_STEP | ST_TERMINATED)
    return (fmi2Status)rt_directional(RT(c), unknown, nUnknown, known, nKnown, dvKnown, dvUnknown);
}

/* ---- Model Exchange ---- */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    GUARD("fmi2EnterEventMode", ST_EVENT | ST_CONT)
    rt_set_state(RT(c), ST_EVENT);
    return fmi2OK;
}

/* The whole event iteration runs here, so one call always converges the discrete states. */
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    int changed, defined, status;
    double next;
    GUARD("fmi2NewDiscreteStates", ST_EVENT)
    status = rt_event_update(RT(c), &changed, &defined, &next);
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = rt_terminate_requested(RT(c)) ? fmi2True : fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = changed ? fmi2True : fmi2False;
    info->nextEventTimeDefined = defined ? fmi2True : fmi2False;
    info->nextEventTime = next;
    return (fmi2Status)status;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    GUARD("fmi2EnterContinuousTimeMode", ST_EVENT)
    if (rt_inputs_pending(RT(c))) {  /* their events have not run: fmi2NewDiscreteStates is due */
        rt_log(RT(c), RT_ERROR, "logStatusError", "fmi2EnterContinuousTimeMode: an Integer or Boolean input was set "
               "in event mode; call fmi2NewDiscreteStates first");
        return fmi2Error;
    }
    rt_set_state(RT(c), ST_CONT);
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePrior, fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminate) {
    (void)noSetFMUStatePrior;
    GUARD("fmi2CompletedIntegratorStep", ST_CONT)
    *enterEventMode = fmi2False;
    *terminate = fmi2False;
    return (fmi2Status)rt_completed_step(RT(c));
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    GUARD("fmi2SetTime", ST_EVENT | ST_CONT)
    return (fmi2Status)rt_set_time(RT(c), time);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    GUARD("fmi2SetContinuousStates", ST_CONT)
    return (fmi2Status)rt_set_states(RT(c), x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    GUARD("fmi2GetDerivatives", ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED)
    return (fmi2Status)rt_get_derivatives(RT(c), dx, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real ind[], size_t ni) {
    GUARD("fmi2GetEventIndicators", ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED)
    return (fmi2Status)rt_event_indicators(RT(c), ind, ni);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    GUARD("fmi2GetContinuousStates", ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED)
    return (fmi2Status)rt_get_states(RT(c), x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    GUARD("fmi2GetNominalsOfContinuousStates", ST_ANY & ~ST_ERROR)
    return (fmi2Status)rt_get_nominals(RT(c), x, nx);
}

/* ---- Co-Simulation ---- */

/* Inside the next doSteps an input is extrapolated linearly with its first derivative (canInterpolateInputs);
 * the derivative holds until it is set again. */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    GUARD("fmi2SetRealInputDerivatives", ST_INSTANTIATED | ST_INIT | ST_STEP)
    return (fmi2Status)rt_set_input_derivatives(RT(c), vr, n, order, value);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    if (!c) return fmi2Error;
    rt_log(RT(c), RT_ERROR, "logStatusError", "maxOutputDerivativeOrder is 0");
    return fmi2Error;
}

/* A terminate() inside the step ends it at the event: fmi2Discard, then fmi2Terminated and
 * fmi2LastSuccessfulTime tell the master why and where. */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePrior) {
    int status;
    (void)noSetFMUStatePrior;
    GUARD("fmi2DoStep", ST_STEP)
    status = rt_do_step(RT(c), t, h);
    return status <= RT_WARNING && rt_terminate_requested(RT(c)) ? fmi2Discard : (fmi2Status)status;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    GUARD("fmi2CancelStep", ST_STEP)
    rt_log(RT(c), RT_ERROR, "logStatusError", "fmi2CancelStep: doStep is synchronous");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    if (!c) return fmi2Error;
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (!c) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) { *value = rt_time(RT(c)); return fmi2OK; }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    return c ? fmi2Discard : fmi2Error;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    if (!c) return fmi2Error;
    if (s == fmi2Terminated) { *value = rt_terminate_requested(RT(c)) ? fmi2True : fmi2False; return fmi2OK; }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    return c ? fmi2Discard : fmi2Error;
}
