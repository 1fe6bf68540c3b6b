/* FMI 3.0 Model Exchange and Co-Simulation layer of the test FMUs (every FMI 3 type). Functions
 * the tests do not need (clocks, FMU state, adjoint derivatives) are generated stubs returning fmi3Error. */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "model.h"

#define M ((Inst *)c)
#define B(mode) (1 << (mode))
#define REQUIRE(mask) do { if (!c) return fmi3Error; if (!((1 << M->mode) & (mask))) { \
    log_msg(M, 3, "logStatusError", "%s: illegal call sequence", __func__); return fmi3Error; } } while (0)

const char *fmi3GetVersion(void) { return fmi3Version; }

static Inst *create(fmi3String name, fmi3String token, bool cs, bool logging, void *env, fmi3LogMessageCallback logger) {
    if (strcmp(token, MODEL_GUID) != 0) {
        if (logger) logger(env, fmi3Error, "logStatusError", "wrong instantiation token");
        return NULL;
    }
    Inst *m = calloc(1, sizeof(Inst));
    m->v = calloc(NV, sizeof(Value));
    m->name = strdup(name);
    m->env = env;
    m->logger = (void *)logger;
    m->fmi = 3;
    m->cs = cs;
    m->logging = logging;
    m->mode = MODE_INSTANTIATED;
    set_starts(m);
    return m;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                          fmi3Boolean logging, fmi3InstanceEnvironment env, fmi3LogMessageCallback logger) {
    (void)resources; (void)visible;
    return create(name, token, false, logging, env, logger);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                         fmi3Boolean logging, fmi3Boolean event_mode_used, fmi3Boolean early_return_allowed,
                                         const fmi3ValueReference required[], size_t n_required,
                                         fmi3InstanceEnvironment env, fmi3LogMessageCallback logger,
                                         fmi3IntermediateUpdateCallback update) {
    (void)resources; (void)visible; (void)required; (void)n_required; (void)update;
    if (event_mode_used) {
        if (logger) logger(env, fmi3Error, "logStatusError", "event mode is not supported (hasEventMode = false)");
        return NULL;
    }
    if (early_return_allowed && !VARIABLE_STEP) {
        if (logger) logger(env, fmi3Error, "logStatusError",
                           "early return is not supported (canReturnEarlyAfterIntermediateUpdate = false)");
        return NULL;
    }
    Inst *m = create(name, token, true, logging, env, logger);
    if (m) m->early_return_allowed = early_return_allowed;
    return m;
}

void fmi3FreeInstance(fmi3Instance c) {
    if (!c) return;
    free_values(M);
    free(M->v);
    free((void *)M->name);
    free(M);
}

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cats[]) {
    (void)n; (void)cats;
    M->logging = on;
    return fmi3OK;
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean tol_defined, fmi3Float64 tol, fmi3Float64 start,
                                       fmi3Boolean stop_defined, fmi3Float64 stop) {
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    REQUIRE(B(MODE_INSTANTIATED));
    M->time = start;
    M->mode = MODE_INIT;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    REQUIRE(B(MODE_INIT));
    model_init(M);
    model_calc(M);
    M->mode = M->cs ? MODE_STEP : MODE_EVENT;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    REQUIRE(B(MODE_CONT) | B(MODE_EVENT));
    M->from_cont = M->mode == MODE_CONT;
    M->mode = MODE_EVENT;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance c) {
    REQUIRE(B(MODE_EVENT) | B(MODE_CONT) | B(MODE_STEP) | B(MODE_TERMINATED));
    M->mode = MODE_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance c) {
    free_values(M);
    memset(M->v, 0, NV * sizeof(Value));
    M->mode = MODE_INSTANTIATED;
    M->terminate = M->cs_terminated = M->next_event_defined = false;
    M->time = 0;
    set_starts(M);
    return fmi3OK;
}

/* --- values: one getter and setter per numeric type -------------------------------------- */
#define NUMERIC(Name, ctype, code, field)                                                                       \
    fmi3Status fmi3Get##Name(fmi3Instance c, const fmi3ValueReference vr[], size_t n, ctype values[], size_t nv) { \
        if (nv < n) return fmi3Error;                                                                       \
        refresh(M);                                                                                         \
        for (size_t i = 0; i < n; i++) {                                                                    \
            if (!check_vr(M, vr[i], code, false, __func__)) return fmi3Error;                               \
            values[i] = (ctype)M->v[vr[i]].field;                                                           \
        }                                                                                                   \
        return fmi3OK;                                                                                      \
    }                                                                                                       \
    fmi3Status fmi3Set##Name(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const ctype values[], size_t nv) { \
        if (nv < n) return fmi3Error;                                                                       \
        for (size_t i = 0; i < n; i++) {                                                                    \
            if (!check_vr(M, vr[i], code, true, __func__)) return fmi3Error;                                \
            M->v[vr[i]].field = values[i];                                                                  \
        }                                                                                                   \
        return fmi3OK;                                                                                      \
    }

NUMERIC(Float64, fmi3Float64, T_F64, f64)
NUMERIC(Float32, fmi3Float32, T_F32, f32)
NUMERIC(Int8, fmi3Int8, T_I8, i)
NUMERIC(UInt8, fmi3UInt8, T_U8, u)
NUMERIC(Int16, fmi3Int16, T_I16, i)
NUMERIC(UInt16, fmi3UInt16, T_U16, u)
NUMERIC(Int32, fmi3Int32, T_I32, i)
NUMERIC(UInt32, fmi3UInt32, T_U32, u)
NUMERIC(UInt64, fmi3UInt64, T_U64, u)
NUMERIC(Boolean, fmi3Boolean, T_BOOL, b)

/* Int64 carries Int64 variables and enumerations */
static bool int64_vr(Inst *m, unsigned vr, bool setting, const char *fn) {
    if (vr < NV && VARS[vr].type == T_ENUM) return check_vr(m, vr, T_ENUM, setting, fn);
    return check_vr(m, vr, T_I64, setting, fn);
}

fmi3Status fmi3GetInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Int64 values[], size_t nv) {
    if (nv < n) return fmi3Error;
    refresh(M);
    for (size_t i = 0; i < n; i++) {
        if (!int64_vr(M, vr[i], false, __func__)) return fmi3Error;
        values[i] = M->v[vr[i]].i;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Int64 values[], size_t nv) {
    if (nv < n) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        if (!int64_vr(M, vr[i], true, __func__)) return fmi3Error;
        M->v[vr[i]].i = values[i];
    }
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3String values[], size_t nv) {
    if (nv < n) return fmi3Error;
    refresh(M);
    for (size_t i = 0; i < n; i++) {
        if (!check_vr(M, vr[i], T_STR, false, __func__)) return fmi3Error;
        values[i] = M->v[vr[i]].s ? M->v[vr[i]].s : "";
    }
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3String values[], size_t nv) {
    if (nv < n) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        if (!check_vr(M, vr[i], T_STR, true, __func__)) return fmi3Error;
        free(M->v[vr[i]].s);
        M->v[vr[i]].s = strdup(values[i] ? values[i] : "");
    }
    return fmi3OK;
}

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n, size_t sizes[], fmi3Binary values[],
                         size_t nv) {
    if (nv < n) return fmi3Error;
    refresh(M);
    for (size_t i = 0; i < n; i++) {
        if (!check_vr(M, vr[i], T_BIN, false, __func__)) return fmi3Error;
        sizes[i] = M->v[vr[i]].nbin;
        values[i] = M->v[vr[i]].bin;
    }
    return fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const size_t sizes[],
                         const fmi3Binary values[], size_t nv) {
    if (nv < n) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        if (!check_vr(M, vr[i], T_BIN, true, __func__)) return fmi3Error;
        Value *x = &M->v[vr[i]];
        free(x->bin);
        x->bin = malloc(sizes[i] ? sizes[i] : 1);
        memcpy(x->bin, values[i], sizes[i]);
        x->nbin = sizes[i];
    }
    return fmi3OK;
}

/* --- Model Exchange ---------------------------------------------------------------------- */
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *need_update, fmi3Boolean *terminate,
                                    fmi3Boolean *nominals_changed, fmi3Boolean *values_changed,
                                    fmi3Boolean *next_defined, fmi3Float64 *next_time) {
    REQUIRE(B(MODE_EVENT));
    bool time_event = M->from_cont && M->next_event_defined && M->time >= M->next_event - 1e-13;
    bool state_event = M->from_cont && !time_event;
    M->from_cont = false;
    *need_update = event_update(M, time_event, state_event);
    *terminate = M->terminate;
    *nominals_changed = fmi3False;
    *values_changed = M->values_changed;
    *next_defined = M->next_event_defined;
    *next_time = M->next_event;
    return fmi3OK;
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference unknown[], size_t nu,
                                        const fmi3ValueReference known[], size_t nk, const fmi3Float64 seed[],
                                        size_t nseed, fmi3Float64 sensitivity[], size_t nsens) {
    REQUIRE(B(MODE_INIT) | B(MODE_EVENT) | B(MODE_CONT) | B(MODE_STEP));
    if (nseed != nk || nsens != nu) return fmi3Error;
    return directional_derivative(M, unknown, nu, known, nk, seed, sensitivity) ? fmi3OK : fmi3Error;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    REQUIRE(B(MODE_EVENT));
    M->mode = MODE_CONT;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean no_set_prior, fmi3Boolean *enter_event,
                                       fmi3Boolean *terminate) {
    (void)no_set_prior;
    REQUIRE(B(MODE_CONT));
    refresh(M);
    *enter_event = model_step_completed(M) ? fmi3True : fmi3False;
    *terminate = M->terminate;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) {
    REQUIRE(B(MODE_EVENT) | B(MODE_CONT));
    M->time = t;
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx) {
    REQUIRE(B(MODE_CONT) | B(MODE_EVENT));
    if (nx != NX) return fmi3Error;
    set_states(M, x);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    if (nx != NX) return fmi3Error;
    get_states(M, x);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t nx) {
    if (nx != NX) return fmi3Error;
    M->v[0].f64 = M->time;
    get_derivatives(M, dx);
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t nz) {
    if (nz != NZ) return fmi3Error;
    refresh(M);
    model_indicators(M, z);
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 nominal[], size_t nx) {
    (void)c;
    for (size_t i = 0; i < nx; i++) nominal[i] = 1.0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *nz) {
    (void)c;
    *nz = NZ;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *nx) {
    (void)c;
    *nx = NX;
    return fmi3OK;
}

/* --- Co-Simulation ----------------------------------------------------------------------- */
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean no_set_prior, fmi3Boolean *event_needed,
                      fmi3Boolean *terminate, fmi3Boolean *early_return, fmi3Float64 *last_time) {
    (void)no_set_prior;
    REQUIRE(B(MODE_STEP));
    if (M->cs_terminated) {
        log_msg(M, 3, "logStatusError", "fmi3DoStep after the model asked to terminate at t = %g", M->time);
        return fmi3Error;
    }
    if (t - M->time > 1e-12 || M->time - t > 1e-12) {
        log_msg(M, 3, "logStatusError", "fmi3DoStep: communication point %g is not the FMU's time %g", t, M->time);
        return fmi3Error;
    }
    if (!cs_check_step(M, h)) return fmi3Error;
    M->time = t;
    int early = cs_step(M, h);
    *event_needed = fmi3False;
    *terminate = M->cs_terminated;
    *early_return = early && !M->cs_terminated;
    *last_time = M->time;
    return fmi3OK;
}
