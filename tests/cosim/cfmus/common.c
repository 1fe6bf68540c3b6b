/* Parts of the test FMUs shared by the FMI 2 and FMI 3 layers: values, logging, the
 * event update and the Co-Simulation driver (RK4 with event location by bisection). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

/* internal step of the Co-Simulation driver; RK4 is exact for the ball's piecewise-constant
 * acceleration, so only the event location (to EVENT_TOL) separates it from the truth */
#define CS_DT 1e-3
#define EVENT_TOL 1e-12

typedef void (*Logger2)(void *env, const char *instance, int status, const char *category, const char *message, ...);
typedef void (*Logger3)(void *env, int status, const char *category, const char *message);

void log_msg(Inst *m, int status, const char *category, const char *fmt, ...) {
    char buf[512];
    va_list ap;
    if (!m->logger || (status == 0 && !m->logging)) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (m->fmi == 2)
        ((Logger2)m->logger)(m->env, m->name, status, category, "%s", buf);
    else
        ((Logger3)m->logger)(m->env, status, category, buf);
}

static const char *TYPE_NAMES[] = {"Float64", "Float32", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32",
                                   "Int64", "UInt64", "Boolean", "String", "Binary", "Enumeration"};

bool check_vr(Inst *m, unsigned vr, VType t, bool setting, const char *fn) {
    if (vr >= NV) {
        log_msg(m, 3, "logStatusError", "%s: unknown value reference %u", fn, vr);
        return false;
    }
    if (VARS[vr].type != t) {
        log_msg(m, 3, "logStatusError", "%s: value reference %u is a %s, not a %s", fn, vr,
                TYPE_NAMES[VARS[vr].type], TYPE_NAMES[t]);
        return false;
    }
    if (setting && !VARS[vr].settable) {
        log_msg(m, 3, "logStatusError", "%s: value reference %u cannot be set", fn, vr);
        return false;
    }
    return true;
}

void set_starts(Inst *m) { gen_set_starts(m); }

void refresh(Inst *m) {
    m->v[0].f64 = m->time;
    model_calc(m);
}

void free_values(Inst *m) {
    for (int i = 0; i < NV; i++) {
        free(m->v[i].s);
        free(m->v[i].bin);
        m->v[i].s = NULL;
        m->v[i].bin = NULL;
    }
}

void get_states(Inst *m, double x[]) {
    for (int i = 0; i < NX; i++) x[i] = X(STATE_VR[i]).f64;
}

void set_states(Inst *m, const double x[]) {
    for (int i = 0; i < NX; i++) X(STATE_VR[i]).f64 = x[i];
}

void get_derivatives(Inst *m, double dx[]) {
    model_calc(m);
    for (int i = 0; i < NX; i++) dx[i] = X(DER_VR[i]).f64;
}

__attribute__((weak)) bool model_step_completed(Inst *m) {
    (void)m;
    return false;
}

bool event_update(Inst *m, bool time_event, bool state_event) {
    m->values_changed = false;
    bool again = model_event(m, time_event, state_event);
    model_calc(m);
    return again && !m->terminate;
}

static void rk4(Inst *m, const double x0[], double t0, double h, double x[]) {
    double k[4][NX > 0 ? NX : 1], xt[NX > 0 ? NX : 1];
    static const double c[4] = {0.0, 0.5, 0.5, 1.0};
    for (int s = 0; s < 4; s++) {
        for (int i = 0; i < NX; i++) xt[i] = s ? x0[i] + c[s] * h * k[s - 1][i] : x0[i];
        m->time = t0 + c[s] * h;
        set_states(m, xt);
        get_derivatives(m, k[s]);
    }
    for (int i = 0; i < NX; i++) x[i] = x0[i] + h / 6.0 * (k[0][i] + 2 * k[1][i] + 2 * k[2][i] + k[3][i]);
    m->time = t0 + h;
    set_states(m, x);
    model_calc(m);
}

static bool crossed(double a, double b) { return (a > 0 && b <= 0) || (a < 0 && b >= 0); }

static bool any_crossed(const double za[], const double zb[]) {
    for (int i = 0; i < NZ; i++)
        if (crossed(za[i], zb[i])) return true;
    return false;
}

int cs_step(Inst *m, double h) {
    double t_end = m->time + h;
    double z0[NZ > 0 ? NZ : 1], z1[NZ > 0 ? NZ : 1];
    double x0[NX > 0 ? NX : 1], x1[NX > 0 ? NX : 1];
    model_calc(m);
    model_indicators(m, z0);
    while (m->time < t_end - 1e-13 * fmax(1.0, fabs(t_end))) {
        double t0 = m->time, dt = fmin(CS_DT, t_end - t0);
        bool time_event = false, state_event = false;
        if (m->next_event_defined && m->next_event <= t0 + dt + 1e-13 * fmax(1.0, fabs(t_end))) {
            dt = m->next_event - t0;
            time_event = true;
        }
        get_states(m, x0);
        rk4(m, x0, t0, dt, x1);
        model_indicators(m, z1);
        if (NZ > 0 && any_crossed(z0, z1)) {
            /* bisection on the step length: lo keeps the signs of z0, hi has a crossing */
            double lo = 0.0, hi = dt;
            while (hi - lo > EVENT_TOL) {
                double mid = 0.5 * (lo + hi);
                rk4(m, x0, t0, mid, x1);
                model_indicators(m, z1);
                if (any_crossed(z0, z1)) hi = mid; else lo = mid;
            }
            rk4(m, x0, t0, hi, x1);
            state_event = true;
            time_event = false;
        }
        if (time_event) m->time = m->next_event;  /* exactly, not t0 + (next - t0) */
        if (time_event || state_event) {
            while (event_update(m, time_event, state_event)) time_event = state_event = false;
            if (m->terminate) {
                m->cs_terminated = true;
                return 1;
            }
            model_indicators(m, z0);
            if (m->early_return_allowed && m->time < t_end - 1e-13 * fmax(1.0, fabs(t_end))) return 1;
        } else {
            memcpy(z0, z1, sizeof z0);
        }
    }
    m->time = t_end;
    return 0;
}
