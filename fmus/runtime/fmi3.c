/* FMI 3.0 layer (Model Exchange and Co-Simulation) over the shared runtime. */
#include "fmi3Functions.h"
#include "runtime.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    Instance *rt;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Fmi3;

static void log3(void *env, int status, const char *category, const char *message) {
    Fmi3 *f = env;
    if (f->log) f->log(f->env, (fmi3Status)status, category, message);
}

#define RT(c) (((Fmi3 *)(c))->rt)
#define GUARD(fn, states) \
    if (!c) return fmi3Error; \
    if (!rt_allowed(RT(c), fn, states)) return fmi3Error;
#define REFUSE(fn, why)                                       \
    if (!c) return fmi3Error;                                 \
    rt_log(RT(c), RT_ERROR, "logStatusError", fn ": " why);  \
    return fmi3Error;

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cats[]) {
    (void)n; (void)cats;
    GUARD("fmi3SetDebugLogging", ST_ANY)
    rt_set_logging(RT(c), on);
    return fmi3OK;
}

static fmi3Instance instantiate(fmi3String name, fmi3String token, int is_cs, fmi3Boolean logging,
                                fmi3InstanceEnvironment env, fmi3LogMessageCallback log) {
    Fmi3 *f;
    if (!token || strcmp(token, MODEL.token) != 0) {
        if (log) log(env, fmi3Error, "logStatusError", "instantiation token mismatch");
        return NULL;
    }
    f = calloc(1, sizeof *f);
    if (!f) return NULL;
    f->env = env;
    f->log = log;
    f->rt = rt_instantiate(name, is_cs, log3, f, logging);
    if (!f->rt) { free(f); return NULL; }
    return f;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                          fmi3Boolean logging, fmi3InstanceEnvironment env, fmi3LogMessageCallback log) {
    (void)resources; (void)visible;
    return instantiate(name, token, 0, logging, env, log);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                         fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference required[], size_t nRequired,
                                         fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback update) {
    (void)resources; (void)visible; (void)eventModeUsed; (void)earlyReturnAllowed; (void)required; (void)nRequired; (void)update;
    return instantiate(name, token, 1, logging, env, log);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                               fmi3Boolean logging, fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                               fmi3ClockUpdateCallback clock, fmi3LockPreemptionCallback lock,
                                               fmi3UnlockPreemptionCallback unlock) {
    (void)name; (void)token; (void)resources; (void)visible; (void)logging; (void)clock; (void)lock; (void)unlock;
    if (log) log(env, fmi3Error, "logStatusError", "Scheduled Execution is not supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance c) {
    if (!c) return;
    rt_free(RT(c));
    free(c);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean tolDefined, fmi3Float64 tol, fmi3Float64 start,
                                       fmi3Boolean stopDefined, fmi3Float64 stop) {
    GUARD("fmi3EnterInitializationMode", ST_INSTANTIATED)
    rt_setup(RT(c), tolDefined, tol, start, stopDefined, stop);
    return (fmi3Status)rt_enter_init(RT(c));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    GUARD("fmi3ExitInitializationMode", ST_INIT)
    return (fmi3Status)rt_exit_init(RT(c));
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    GUARD("fmi3EnterEventMode", ST_EVENT | ST_CONT | ST_STEP)
    if (rt_state(RT(c)) != ST_STEP) rt_set_state(RT(c), ST_EVENT);
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance c) {
    GUARD("fmi3Terminate", ST_EVENT | ST_CONT | ST_STEP | ST_ERROR)
    if (rt_state(RT(c)) == ST_ERROR) { rt_set_state(RT(c), ST_TERMINATED); return fmi3OK; }
    return (fmi3Status)rt_terminate(RT(c));
}

fmi3Status fmi3Reset(fmi3Instance c) {
    GUARD("fmi3Reset", ST_ANY)
    return (fmi3Status)rt_reset(RT(c));
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[], size_t n) {
    GUARD("fmi3GetFloat64", ST_ANY & ~ST_ERROR)
    if (n != nvr) { REFUSE("fmi3GetFloat64", "nValues must equal nValueReferences (scalar variables only)") }
    return (fmi3Status)rt_get(RT(c), vr, nvr, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[], size_t n) {
    GUARD("fmi3SetFloat64", ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_CONT | ST_STEP)
    if (n != nvr) { REFUSE("fmi3SetFloat64", "nValues must equal nValueReferences (scalar variables only)") }
    return (fmi3Status)rt_set(RT(c), vr, nvr, values, RT_REAL);
}

/* The models have Float64, Int32, Boolean and String variables only. */
#define NO_GET(T, CT)                                                                                     \
    fmi3Status fmi3Get##T(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, CT values[], size_t n) { \
        (void)vr; (void)values; (void)n;                                                                  \
        if (nvr == 0 && c) return fmi3OK;                                                                 \
        REFUSE("fmi3Get" #T, "the model has no such variables")                                          \
    }
#define NO_SET(T, CT)                                                                                           \
    fmi3Status fmi3Set##T(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const CT values[], size_t n) { \
        (void)vr; (void)values; (void)n;                                                                        \
        if (nvr == 0 && c) return fmi3OK;                                                                       \
        REFUSE("fmi3Set" #T, "the model has no such variables")                                                \
    }
#define NO_TYPE(T, CT) NO_GET(T, CT) NO_SET(T, CT)
NO_TYPE(Float32, fmi3Float32)
NO_TYPE(Int8, fmi3Int8)
NO_TYPE(UInt8, fmi3UInt8)
NO_TYPE(Int16, fmi3Int16)
NO_TYPE(UInt16, fmi3UInt16)
/* Integer and Boolean variables: discrete ones computed by the model, parameters settable before
 * initialization ends (rt_set checks which); all held as doubles in the value array. */
#define GET_AS(T, CT, convert)                                                                                 \
    fmi3Status fmi3Get##T(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, CT values[], size_t n) { \
        double buf[64];                                                                                        \
        size_t i, k;                                                                                           \
        int status = fmi3OK;                                                                                   \
        GUARD("fmi3Get" #T, ST_ANY & ~ST_ERROR)                                                                \
        if (n != nvr) { REFUSE("fmi3Get" #T, "nValues must equal nValueReferences (scalar variables only)") } \
        for (k = 0; k < nvr && status == fmi3OK; k += 64) {                                                    \
            size_t m = nvr - k < 64 ? nvr - k : 64;                                                            \
            status = rt_get(RT(c), vr + k, m, buf);                                                            \
            for (i = 0; i < m; i++) values[k + i] = convert(buf[i]);                                           \
        }                                                                                                      \
        return (fmi3Status)status;                                                                             \
    }
#define AS_INT(x) ((fmi3Int32)(x))
#define AS_BOOL(x) ((x) != 0 ? fmi3True : fmi3False)
GET_AS(Int32, fmi3Int32, AS_INT)
GET_AS(Boolean, fmi3Boolean, AS_BOOL)
#define SET_AS(T, CT, convert, type)                                                                           \
    fmi3Status fmi3Set##T(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const CT values[], size_t n) { \
        double buf[64];                                                                                        \
        size_t i, k;                                                                                           \
        int status = fmi3OK;                                                                                   \
        GUARD("fmi3Set" #T, ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_CONT | ST_STEP)                          \
        if (n != nvr) { REFUSE("fmi3Set" #T, "nValues must equal nValueReferences (scalar variables only)") } \
        for (k = 0; k < nvr && status == fmi3OK; k += 64) {                                                    \
            size_t m = nvr - k < 64 ? nvr - k : 64;                                                            \
            for (i = 0; i < m; i++) buf[i] = convert(values[k + i]);                                           \
            status = rt_set(RT(c), vr + k, m, buf, type);                                                      \
        }                                                                                                      \
        return (fmi3Status)status;                                                                             \
    }
#define FROM_INT(x) ((double)(x))
#define FROM_BOOL(x) ((x) ? 1.0 : 0.0)
SET_AS(Int32, fmi3Int32, FROM_INT, RT_INTEGER)
SET_AS(Boolean, fmi3Boolean, FROM_BOOL, RT_BOOLEAN)
NO_TYPE(UInt32, fmi3UInt32)
NO_TYPE(Int64, fmi3Int64)
NO_TYPE(UInt64, fmi3UInt64)

fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3String values[], size_t n) {
    GUARD("fmi3GetString", ST_ANY & ~ST_ERROR)
    if (n != nvr) { REFUSE("fmi3GetString", "nValues must equal nValueReferences (scalar variables only)") }
    return (fmi3Status)rt_get_strings(RT(c), vr, nvr, values);
}

fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[],
                         size_t n) {
    GUARD("fmi3SetString", ST_INSTANTIATED | ST_INIT)
    if (n != nvr) { REFUSE("fmi3SetString", "nValues must equal nValueReferences (scalar variables only)") }
    return (fmi3Status)rt_set_strings(RT(c), vr, nvr, values);
}

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t sizes[], fmi3Binary values[], size_t n) {
    (void)vr; (void)nvr; (void)sizes; (void)values; (void)n;
    REFUSE("fmi3GetBinary", "the model has no such variables")
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const size_t sizes[],
                         const fmi3Binary values[], size_t n) {
    (void)vr; (void)nvr; (void)sizes; (void)values; (void)n;
    REFUSE("fmi3SetBinary", "the model has no such variables")
}

fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    (void)vr; (void)nvr; (void)values;
    REFUSE("fmi3GetClock", "the model has no clocks")
}

fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    (void)vr; (void)nvr; (void)values;
    REFUSE("fmi3SetClock", "the model has no clocks")
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr, size_t *n) {
    (void)vr; (void)n;
    REFUSE("fmi3GetNumberOfVariableDependencies", "dependencies are not provided")
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent, size_t ei[], fmi3ValueReference ind[],
                                       size_t eii[], fmi3DependencyKind kinds[], size_t n) {
    (void)dependent; (void)ei; (void)ind; (void)eii; (void)kinds; (void)n;
    REFUSE("fmi3GetVariableDependencies", "dependencies are not provided")
}

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *state) {
    GUARD("fmi3GetFMUState", ST_ANY & ~ST_ERROR)
    *state = rt_get_fmu_state(RT(c));
    return *state ? fmi3OK : fmi3Error;
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) {
    GUARD("fmi3SetFMUState", ST_ANY & ~ST_ERROR)
    return (fmi3Status)rt_set_fmu_state(RT(c), state);
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *state) {
    if (!c || !state) return fmi3Error;
    rt_free_fmu_state(*state);
    *state = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState state, size_t *size) {
    (void)state;
    if (!c) return fmi3Error;
    *size = rt_serialized_size(RT(c));
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState state, fmi3Byte bytes[], size_t size) {
    if (!c) return fmi3Error;
    return (fmi3Status)rt_serialize(RT(c), state, (char *)bytes, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte bytes[], size_t size, fmi3FMUState *state) {
    if (!c) return fmi3Error;
    *state = rt_deserialize(RT(c), (const char *)bytes, size);
    return *state ? fmi3OK : fmi3Error;
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[],
                                        size_t nk, const fmi3Float64 seed[], size_t ns, fmi3Float64 sens[], size_t nsens) {
    GUARD("fmi3GetDirectionalDerivative", ST_INIT | ST_EVENT | ST_CONT | ST_STEP | ST_TERMINATED)
    if (ns != nk || nsens != nu) { REFUSE("fmi3GetDirectionalDerivative", "scalar variables only: nSeed = nKnowns, nSensitivity = nUnknowns") }
    return (fmi3Status)rt_directional(RT(c), u, nu, k, nk, seed, sens);
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[],
                                    size_t nk, const fmi3Float64 seed[], size_t ns, fmi3Float64 sens[], size_t nsens) {
    (void)u; (void)nu; (void)k; (void)nk; (void)seed; (void)ns; (void)sens; (void)nsens;
    REFUSE("fmi3GetAdjointDerivative", "not provided")
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) { REFUSE("fmi3EnterConfigurationMode", "no structural parameters") }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) { REFUSE("fmi3ExitConfigurationMode", "no structural parameters") }

fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Float64 iv[], fmi3IntervalQualifier q[]) {
    (void)vr; (void)n; (void)iv; (void)q;
    REFUSE("fmi3GetIntervalDecimal", "the model has no clocks")
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3UInt64 cnt[], fmi3UInt64 res[],
                                   fmi3IntervalQualifier q[]) {
    (void)vr; (void)n; (void)cnt; (void)res; (void)q;
    REFUSE("fmi3GetIntervalFraction", "the model has no clocks")
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Float64 s[]) {
    (void)vr; (void)n; (void)s;
    REFUSE("fmi3GetShiftDecimal", "the model has no clocks")
}
fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3UInt64 cnt[], fmi3UInt64 res[]) {
    (void)vr; (void)n; (void)cnt; (void)res;
    REFUSE("fmi3GetShiftFraction", "the model has no clocks")
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Float64 iv[]) {
    (void)vr; (void)n; (void)iv;
    REFUSE("fmi3SetIntervalDecimal", "the model has no clocks")
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 cnt[], const fmi3UInt64 res[]) {
    (void)vr; (void)n; (void)cnt; (void)res;
    REFUSE("fmi3SetIntervalFraction", "the model has no clocks")
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Float64 s[]) {
    (void)vr; (void)n; (void)s;
    REFUSE("fmi3SetShiftDecimal", "the model has no clocks")
}
fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 cnt[], const fmi3UInt64 res[]) {
    (void)vr; (void)n; (void)cnt; (void)res;
    REFUSE("fmi3SetShiftFraction", "the model has no clocks")
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) {
    GUARD("fmi3EvaluateDiscreteStates", ST_ANY & ~ST_ERROR)
    return fmi3OK;
}

/* The whole event iteration runs here, so one call always converges the discrete states. */
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needUpdate, fmi3Boolean *terminate, fmi3Boolean *nominalsChanged,
                                    fmi3Boolean *valuesChanged, fmi3Boolean *nextDefined, fmi3Float64 *next) {
    int changed = 0, defined = 0, status = fmi3OK;
    double t_next = 0;
    GUARD("fmi3UpdateDiscreteStates", ST_EVENT | ST_STEP)
    if (rt_state(RT(c)) == ST_EVENT) status = rt_event_update(RT(c), &changed, &defined, &t_next);
    *needUpdate = fmi3False;
    *terminate = rt_terminate_requested(RT(c)) ? fmi3True : fmi3False;
    *nominalsChanged = fmi3False;
    *valuesChanged = changed ? fmi3True : fmi3False;
    *nextDefined = defined ? fmi3True : fmi3False;
    *next = t_next;
    return (fmi3Status)status;
}

/* ---- Model Exchange ---- */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    GUARD("fmi3EnterContinuousTimeMode", ST_EVENT)
    if (rt_inputs_pending(RT(c))) {  /* their events have not run: fmi3UpdateDiscreteStates is due */
        rt_log(RT(c), RT_ERROR, "logStatusError", "fmi3EnterContinuousTimeMode: an Integer or Boolean input was set "
               "in event mode; call fmi3UpdateDiscreteStates first");
        return fmi3Error;
    }
    rt_set_state(RT(c), ST_CONT);
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSetPrior, fmi3Boolean *enterEventMode, fmi3Boolean *terminate) {
    (void)noSetPrior;
    GUARD("fmi3CompletedIntegratorStep", ST_CONT)
    *enterEventMode = fmi3False;
    *terminate = fmi3False;
    return (fmi3Status)rt_completed_step(RT(c));
}

fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) {
    GUARD("fmi3SetTime", ST_EVENT | ST_CONT)
    return (fmi3Status)rt_set_time(RT(c), t);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n) {
    GUARD("fmi3SetContinuousStates", ST_CONT)
    return (fmi3Status)rt_set_states(RT(c), x, n);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t n) {
    GUARD("fmi3GetContinuousStateDerivatives", ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED)
    return (fmi3Status)rt_get_derivatives(RT(c), dx, n);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 ind[], size_t n) {
    GUARD("fmi3GetEventIndicators", ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED)
    return (fmi3Status)rt_event_indicators(RT(c), ind, n);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    GUARD("fmi3GetContinuousStates", ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED)
    return (fmi3Status)rt_get_states(RT(c), x, n);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    GUARD("fmi3GetNominalsOfContinuousStates", ST_ANY & ~ST_ERROR)
    return (fmi3Status)rt_get_nominals(RT(c), x, n);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) {
    if (!c) return fmi3Error;
    *n = (size_t)MODEL.ng;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) {
    if (!c) return fmi3Error;
    *n = (size_t)MODEL.nx;
    return fmi3OK;
}

/* ---- Co-Simulation ---- */

fmi3Status fmi3EnterStepMode(fmi3Instance c) {
    GUARD("fmi3EnterStepMode", ST_EVENT | ST_STEP)
    rt_set_state(RT(c), ST_STEP);
    return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t n) {
    (void)vr; (void)nvr; (void)orders; (void)values; (void)n;
    REFUSE("fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0")
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior, fmi3Boolean *eventNeeded,
                      fmi3Boolean *terminate, fmi3Boolean *earlyReturn, fmi3Float64 *lastTime) {
    int status;
    (void)noSetPrior;
    GUARD("fmi3DoStep", ST_STEP)
    status = rt_do_step(RT(c), t, h);
    *eventNeeded = fmi3False;
    /* a terminate() stopped the step at its event, lastSuccessfulTime (not an early return) */
    *terminate = rt_terminate_requested(RT(c)) ? fmi3True : fmi3False;
    *earlyReturn = fmi3False;
    *lastTime = rt_time(RT(c));
    return (fmi3Status)status;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clock, fmi3Float64 t) {
    (void)clock; (void)t;
    REFUSE("fmi3ActivateModelPartition", "Scheduled Execution is not supported")
}
