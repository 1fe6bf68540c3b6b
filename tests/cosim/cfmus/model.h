/* Test FMUs for the master: a tiny model interface shared by the FMI 2 and FMI 3 layers.
 *
 * Every variable lives in one array of Value slots indexed by its value reference (unique
 * across types, as FMI 3 requires and FMI 2 allows). vars.h is generated per model by
 * tests/cosim/cfmu.py from the same table that writes modelDescription.xml. */
#ifndef TEST_MODEL_H
#define TEST_MODEL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef enum { T_F64, T_F32, T_I8, T_U8, T_I16, T_U16, T_I32, T_U32, T_I64, T_U64, T_BOOL, T_STR, T_BIN, T_ENUM } VType;

typedef struct {
    double f64;
    float f32;
    int64_t i;      /* every signed integer type and enumerations */
    uint64_t u;     /* every unsigned integer type */
    bool b;
    char *s;        /* strings, owned (malloc) */
    unsigned char *bin;
    size_t nbin;
} Value;

typedef struct {
    VType type;
    bool settable;  /* inputs and parameters */
} VarInfo;

typedef enum { MODE_INSTANTIATED, MODE_INIT, MODE_EVENT, MODE_CONT, MODE_STEP, MODE_TERMINATED } Mode;

typedef struct Inst {
    Value *v;
    const char *name;
    void *env;
    void *logger;          /* the FMI version's logger callback */
    int fmi;               /* 2 or 3 */
    bool cs;
    bool logging;
    Mode mode;
    double time;
    /* event information the model sets in model_event() */
    bool next_event_defined;
    double next_event;
    bool terminate;
    bool values_changed;
    bool from_cont;        /* event mode entered from continuous-time mode */
    /* the CS driver: early return allowed (FMI 3), whether the last step ended early */
    bool early_return_allowed;
    bool cs_terminated;
    double cs_last_time;
} Inst;

#include "vars.h"

#define X(vr) (m->v[vr])

/* implemented by each model */
void model_init(Inst *m);                 /* after initialization mode: derived start values */
void model_calc(Inst *m);                 /* derivatives and outputs from time, states, inputs */
void model_indicators(Inst *m, double z[]);
/* discrete update at an event; returns true when another iteration is needed */
bool model_event(Inst *m, bool time_event, bool state_event);
/* completedIntegratorStep: returns true to enter event mode, may set m->terminate (common.c
 * defines a default for models without step events) */
bool model_step_completed(Inst *m);

/* shared by the FMI layers (common.c) */
void set_starts(Inst *m);
void refresh(Inst *m);                    /* time variable and model_calc before reading values */
void free_values(Inst *m);
void log_msg(Inst *m, int status, const char *category, const char *fmt, ...);
bool check_vr(Inst *m, unsigned vr, VType t, bool setting, const char *fn);
void get_states(Inst *m, double x[]);
void set_states(Inst *m, const double x[]);
void get_derivatives(Inst *m, double dx[]);
/* one event iteration step as FMI's newDiscreteStates / updateDiscreteStates */
bool event_update(Inst *m, bool time_event, bool state_event);
/* Co-Simulation: advance from m->time by h, handling time and state events inside.
 * Returns 0 when the step completed, 1 when it ended early (event with early return, or
 * termination); m->time is where it stopped. */
int cs_step(Inst *m, double h);
#endif
