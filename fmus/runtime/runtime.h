/* Shared FMI runtime of every FMU built by `fmus`: the model-independent core.
 *
 * The generated part of an FMU is `model_gen.c` (CasADi functions gm_resid, gm_eval,
 * gm_init, gm_bind, gm_start, gm_jac, gm_assert and the event functions gm_event, gm_ind,
 * gm_sample, gm_dstart) and `model_data.c` (the ModelInfo below). This core keeps
 * the value array, runs Newton on algebraic loops and initial equations, and integrates
 * in Co-Simulation with an error-controlled Dormand-Prince 5(4). fmi2.c and fmi3.c map
 * the two FMI versions onto it.
 */
#ifndef FMUS_RUNTIME_H
#define FMUS_RUNTIME_H

#include <stddef.h>

/* Everything but the FMI functions stays inside the shared library, also when an importer
 * builds the FMU from its sources/, so several FMUs in one process never share symbols. */
#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility push(hidden)
#endif

enum { RT_OK = 0, RT_WARNING = 1, RT_DISCARD = 2, RT_ERROR = 3, RT_FATAL = 4 };

/* Call-sequence states (a bit each, so a function lists the states it is allowed in). */
enum {
    ST_INSTANTIATED = 1 << 0,
    ST_INIT = 1 << 1,
    ST_EVENT = 1 << 2,      /* ME event mode */
    ST_CONT = 1 << 3,       /* ME continuous-time mode */
    ST_STEP = 1 << 4,       /* CS step mode */
    ST_TERMINATED = 1 << 5,
    ST_ERROR = 1 << 6,
    ST_ANY = 0x7f
};

typedef struct {
    const char *name;
    const char *token;          /* GUID / instantiation token */
    int np, nx, nu, nw, nz, ndv, ny, nR;
    int nvars;                  /* np + 2 nx + nu + nw */
    const double *start;        /* one per variable; NAN where calculated */
    const double *nominal_x;    /* one per state */
    const char *const *names;   /* one per variable */
    const char *const *z_names;
    const int *settable;        /* one per variable: 1 parameter, 2 state, 3 input, 4 discrete input, 0 not */
    const int *x_free; int nfree;
    const int *p_free; int npfree; /* parameters with fixed=false: unknowns of the initial equations after x_free */
    const int *param_start; int nparam_start;
    const int *jac_rows; int njac;   /* vrs of gm_jac's rows: derivatives, outputs */
    const char *const *assert_text;  /* "file:line: message" of each assert */
    const int *assert_warning; int nassert;  /* 1: AssertionLevel.warning, 0: error */
    const char *const *terminate_text; int nterm;  /* "file:line: message" of each terminate() */
    int nd, ncond, ng, nsample; /* discrete variables, when-condition slots, event indicators, sample()s */
    const int *relation_weak;   /* per indicator: its relation holds at zero (>=, <=) */
    const int *input_companion; /* per input: index (among the inputs) of its companion der(u), or -1 */
    const int *delay_slot; int ndelay; /* index in d of each delay()'s value (gm_delay's outputs) */
    double tolerance, start_time, stop_time;
    int nstr;                   /* String parameters: value references nvars + 1 + k (after FMI 3's time) */
    const char *const *str_start;
    const char *const *str_names;
    const int *din_slot; int ndin;   /* Integer and Boolean inputs: index in d of each (settable 4) */
    const int *types;           /* one per variable: RT_REAL, RT_INTEGER (also enumerations) or RT_BOOLEAN */
    const int *relation_mode;   /* per indicator: index in d of the Boolean its relation is read through between events, or -1 */
    const int *str_constant;    /* per String parameter: 1 if a comparison decided it at translation (not settable) */
} ModelInfo;

extern const ModelInfo MODEL;
/* Why a function translated to C (model_functions.c) failed: its .mo file:line; read and cleared by fail(). */
extern char rt_fn_error[512];
/* A violated warning-level assert of a function translated to C, why its "file:line: message" (a string
 * literal, which names the site): the instance whose FMI call runs logs each site's first violation. */
void rt_fn_warning(const char *why);

typedef void (*rt_logger)(void *env, int status, const char *category, const char *message);

typedef struct Instance Instance;

Instance *rt_instantiate(const char *name, int is_cs, rt_logger log, void *log_env, int logging_on);
void rt_free(Instance *c);
int rt_reset(Instance *c);
void rt_log(Instance *c, int status, const char *category, const char *fmt, ...);
int rt_allowed(Instance *c, const char *fn, int states);
void rt_set_state(Instance *c, int state);
int rt_state(Instance *c);
void rt_set_logging(Instance *c, int on);

int rt_setup(Instance *c, int tolerance_defined, double tolerance, double start_time,
             int stop_defined, double stop_time);
int rt_enter_init(Instance *c);
int rt_exit_init(Instance *c);

int rt_get(Instance *c, const unsigned int *vr, size_t n, double *value);
/* type: the setter's, RT_REAL, RT_INTEGER or RT_BOOLEAN (MODEL.types); another variable's is an error */
enum { RT_REAL = 0, RT_INTEGER = 1, RT_BOOLEAN = 2 };
int rt_set(Instance *c, const unsigned int *vr, size_t n, const double *value, int type);
/* Co-Simulation: first derivatives of inputs, which extrapolate them inside doStep (FMI 2). */
/* String parameters (used in messages only): read any time, set before initialization ends. */
int rt_get_strings(Instance *c, const unsigned int *vr, size_t n, const char **value);
int rt_set_strings(Instance *c, const unsigned int *vr, size_t n, const char *const *value);
int rt_set_input_derivatives(Instance *c, const unsigned int *vr, size_t n, const int *order, const double *value);

/* Model Exchange */
int rt_set_time(Instance *c, double t);
int rt_set_states(Instance *c, const double *x, size_t n);
int rt_get_states(Instance *c, double *x, size_t n);
int rt_get_derivatives(Instance *c, double *dx, size_t n);
int rt_get_nominals(Instance *c, double *x, size_t n);

/* d unknowns / d knowns along seed (unknowns: derivatives, outputs; knowns: states, inputs) */
int rt_directional(Instance *c, const unsigned int *unknowns, size_t nu, const unsigned int *knowns, size_t nk,
                   const double *seed, double *sensitivity);

/* Events (Model Exchange): indicators, and an event at the current time (due samples, state events). */
int rt_event_indicators(Instance *c, double *g, size_t n);
int rt_terminate(Instance *c);  /* the terminal() event, then state Terminated */
/* A terminate() ran at an event: the simulation must end (ME: terminateSimulation; CS: doStep stops there). */
int rt_terminate_requested(Instance *c);
int rt_event_update(Instance *c, int *states_changed, int *next_defined, double *next_time);
/* An Integer or Boolean input was set since the last event iteration (ME: fmi2NewDiscreteStates is due). */
int rt_inputs_pending(Instance *c);

/* Asserts at an accepted point (ME: completed integrator step, event mode). */
int rt_completed_step(Instance *c);

/* Co-Simulation: stops early, at the event, when a terminate() runs (rt_terminate_requested, rt_time). */
int rt_do_step(Instance *c, double t, double h);
double rt_time(Instance *c);

/* FMU state: an opaque copy of everything that evolves. */
void *rt_get_fmu_state(Instance *c);
int rt_set_fmu_state(Instance *c, const void *s);
void rt_free_fmu_state(void *s);
size_t rt_serialized_size(Instance *c);
int rt_serialize(Instance *c, const void *s, char *bytes, size_t size);
void *rt_deserialize(Instance *c, const char *bytes, size_t size);

#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility pop
#endif

#endif
