/* Model-independent core of the FMI runtime; see runtime.h. */
#include "runtime.h"
#include "model_api.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NEWTON_MAX_ITER 50
#define NEWTON_TOL 1e-10
#define MAX_SUBSTEPS 1000000L

typedef int (*casadi_fn)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);
typedef int (*casadi_work)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);

struct Instance {
    char name[256];
    int is_cs, state, logging_on;
    rt_logger log;
    void *log_env;
    double time, tolerance, h_next;
    int dirty, initialized;
    double *v;            /* value array: p | x | dx | u | w */
    double *z, *dv;       /* loop unknowns (warm start), non-state derivatives */
    char *user_set;       /* per variable: set by the importer before initialization */
    /* scratch */
    const casadi_real **arg;
    casadi_real **res;
    casadi_int *iw;
    casadi_real *w;
    double *y, *R, *J, *dy, *ytry;
    int *piv;
    double *k[7], *xs, *xe, *x0, *err; /* x0: Newton's state copy; err: embedded error estimate */
    double *jac, *W;      /* Rosenbrock: full Jacobian of gm_jac, iteration matrix */
    int *pivx, stiff;     /* stiff: Co-Simulation switched to the Rosenbrock method */
    double *ok;           /* assert conditions */
    /* events */
    double *cpre, *cnew, *dnew, *xnew, *flags;  /* when conditions (previous iteration), gm_event results */
    double *ga, *gb, *gt, *xa, *k0a, *xhi;     /* indicators at step start / end / trial; step start */
    double *m, *mprev;                         /* relation values at this event, after the last one */
    double *ipre;         /* Integer and Boolean inputs as the last event iteration saw them: their pre() */
    double *s_start, *s_interval, *s_count;    /* sample(): next instant = start + count * interval */
    int reinit;           /* an event changed the continuous states */
    double *stop;         /* per terminate(): it ran in this event iteration */
    int stop_requested;   /* a terminate() ran: the simulation ends at this event */
    char *warned;         /* per warning-level assert: violated and logged, not yet holding again */
    const char **fn_warned; int nfn_warned, cap_fn_warned;  /* the C functions' warning sites logged (rt_fn_warning) */
    /* delay(): (t, x, dx, d) at accepted points, oldest first; the delays' times, their value scratch */
    double *hist, *dT, *dTmax, *de, *xq, *uq, delay_cap, delay_span;
    int nhist, cap_hist, hold_delays, warned_delay;  /* hold_delays: the self-check gives the delays' values */
    /* Co-Simulation input extrapolation: u(t) = v[u] + du (t - t_u) inside a step */
    double *du, *ut, t_u;
    int slopes;           /* some du is nonzero */
    char **strings;       /* String parameters' values (own copies) */
};

/* Segment offsets in v. */
#define OFF_P 0
#define OFF_X (MODEL.np)
#define OFF_DX (MODEL.np + MODEL.nx)
#define OFF_U (MODEL.np + 2 * MODEL.nx)
#define OFF_W (MODEL.np + 2 * MODEL.nx + MODEL.nu)
#define OFF_D (OFF_W + MODEL.nw)

/* The inputs at time t: as set, or in Co-Simulation extrapolated with their derivatives. */
static const double *inputs_at(Instance *c, double t) {
    int i;
    if (!c->slopes) return c->v + OFF_U;
    for (i = 0; i < MODEL.nu; i++) c->ut[i] = c->v[OFF_U + i] + c->du[i] * (t - c->t_u);
    return c->ut;
}

#define HIST_RECORD (1 + 2 * MODEL.nx + MODEL.nd + MODEL.nu)  /* t, x, dx, d, u */
#define HIST_U (1 + 2 * MODEL.nx + MODEL.nd)

/* Each delay()'s value at time t into its slot in d: its expression at t - T, from the states
 * interpolated on the history (cubic Hermite) with the discrete values recorded there and the inputs
 * interpolated linearly (in Co-Simulation they are held or extrapolated linearly over a step, and a
 * step starts with a record of the inputs as set); at the first record while t - T is before it;
 * without a history yet (initialization), at (t, x, u). */
static void set_delays(Instance *c, double t, const double *x) {
    const int nx = MODEL.nx, R = HIST_RECORD;
    int k;
    if (!MODEL.ndelay || c->hold_delays) return;
    for (k = 0; k < MODEL.ndelay; k++) {
        double tq = t;
        const double *xq = x, *dq = c->v + OFF_D, *uq = inputs_at(c, t);
        if (c->nhist) {
            const double *a = c->hist;
            int lo = 0, hi = c->nhist - 1, i;
            tq = t - c->dT[k];
            while (lo < hi) {  /* the last record at or before tq */
                int mid = (lo + hi + 1) / 2;
                if (c->hist[(size_t)mid * R] <= tq) lo = mid; else hi = mid - 1;
            }
            a = c->hist + (size_t)lo * R;
            dq = a + 1 + 2 * nx;
            uq = a + HIST_U;
            if (tq <= a[0]) {
                tq = a[0];
                xq = a + 1;
            } else {
                const double *b = a + R;
                double h = lo + 1 < c->nhist ? b[0] - a[0] : 0, s = h > 0 ? (tq - a[0]) / h : 0;
                double h00 = (1 + 2 * s) * (1 - s) * (1 - s), h10 = s * (1 - s) * (1 - s), h01 = s * s * (3 - 2 * s), h11 = s * s * (s - 1);
                for (i = 0; i < nx; i++)
                    c->xq[i] = h > 0 ? h00 * a[1 + i] + h10 * h * a[1 + nx + i] + h01 * b[1 + i] + h11 * h * b[1 + nx + i]
                                     : a[1 + i] + a[1 + nx + i] * (tq - a[0]);  /* past the history: extrapolated */
                xq = c->xq;
                if (h > 0) {
                    for (i = 0; i < MODEL.nu; i++) c->uq[i] = a[HIST_U + i] + s * (b[HIST_U + i] - a[HIST_U + i]);
                    uq = c->uq;
                } else {
                    uq = inputs_at(c, tq);
                }
                if (h == 0 && tq - a[0] > 1e-12 * (1 + fabs(tq)) && !c->warned_delay) {
                    c->warned_delay = 1;
                    rt_log(c, RT_WARNING, "logStatusWarning", "delay() at t=%g reads t=%g, after the last recorded "
                           "point t=%g: extrapolated", t, tq, a[0]);
                }
            }
        }
        c->arg[0] = &tq; c->arg[1] = xq; c->arg[2] = uq; c->arg[3] = c->v + OFF_P; c->arg[4] = c->z;
        c->arg[5] = dq;
        c->res[0] = c->de;
        if (gm_delay(c->arg, c->res, c->iw, c->w, 0)) c->de[k] = NAN;
        c->v[OFF_D + MODEL.delay_slot[k]] = c->de[k];
    }
}

/* Append (t, x, dx, d, u) to the delay history (not a repeat of the last record), dropping the records
 * no delay reaches any more. */
static int record(Instance *c, double t, const double *x, const double *dx) {
    const int nx = MODEL.nx, R = HIST_RECORD;
    const double *u = inputs_at(c, t);
    int drop = 0;
    double *r;
    if (!MODEL.ndelay) return RT_OK;
    if (c->nhist) {
        r = c->hist + (size_t)(c->nhist - 1) * R;
        if (r[0] == t && !memcmp(r + 1, x, sizeof(double) * nx) && !memcmp(r + 1 + 2 * nx, c->v + OFF_D, sizeof(double) * MODEL.nd)
            && !memcmp(r + HIST_U, u, sizeof(double) * MODEL.nu))
            return RT_OK;
    }
    while (drop + 1 < c->nhist && c->hist[(size_t)(drop + 1) * R] < t - c->delay_span) drop++;
    if (drop) {
        memmove(c->hist, c->hist + (size_t)drop * R, sizeof(double) * R * (c->nhist - drop));
        c->nhist -= drop;
    }
    if (c->nhist == c->cap_hist) {
        int cap = 2 * c->cap_hist + 16;
        double *grown = realloc(c->hist, sizeof(double) * R * cap);
        if (!grown) return RT_FATAL;
        c->hist = grown;
        c->cap_hist = cap;
    }
    r = c->hist + (size_t)c->nhist * R;
    r[0] = t;
    memcpy(r + 1, x, sizeof(double) * nx);
    memcpy(r + 1 + nx, dx, sizeof(double) * nx);
    memcpy(r + 1 + 2 * nx, c->v + OFF_D, sizeof(double) * MODEL.nd);
    memcpy(r + HIST_U, u, sizeof(double) * MODEL.nu);
    c->nhist++;
    return RT_OK;
}

/* The arguments (t, x, u, p, z, d) every generated model function starts with (the delays set first). */
static void point_args(Instance *c, const double *t, const double *x) {
    set_delays(c, *t, x);
    c->arg[0] = t;
    c->arg[1] = x;
    c->arg[2] = inputs_at(c, *t);
    c->arg[3] = c->v + OFF_P;
    c->arg[4] = c->z;
    c->arg[5] = c->v + OFF_D;
}

static const char *status_category(int status) {
    return status >= RT_ERROR ? "logStatusError" : status == RT_WARNING ? "logStatusWarning" : "logAll";
}

void rt_log(Instance *c, int status, const char *category, const char *fmt, ...) {
    char msg[2048];
    va_list ap;
    if (!c || !c->log || (!c->logging_on && status < RT_WARNING)) return;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    c->log(c->log_env, status, category ? category : status_category(status), msg);
}

char rt_fn_error[512];

static int fail(Instance *c, int status, const char *fmt, ...) {
    char msg[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (rt_fn_error[0]) {  /* a function translated to C failed: say where in the Modelica source */
        rt_log(c, status, status_category(status), "%s: %s", rt_fn_error, msg);
        rt_fn_error[0] = 0;
    } else {
        rt_log(c, status, status_category(status), "%s", msg);
    }
    if (status >= RT_ERROR) c->state = ST_ERROR;
    return status;
}

/* The instance whose FMI call runs (every FMI call passes rt_allowed; one per process, like rt_fn_error):
 * the functions translated to C, called from CasADi's code, have no instance of their own to log through. */
static Instance *running;

void rt_fn_warning(const char *why) {
    Instance *c = running;
    int i;
    if (!c) return;
    for (i = 0; i < c->nfn_warned; i++)
        if (!strcmp(c->fn_warned[i], why)) return;  /* once per site: the solvers call a function many times */
    if (c->nfn_warned == c->cap_fn_warned) {
        int cap = 2 * c->cap_fn_warned + 8;
        const char **grown = realloc(c->fn_warned, cap * sizeof *grown);
        if (grown) { c->fn_warned = grown; c->cap_fn_warned = cap; }
    }
    if (c->nfn_warned < c->cap_fn_warned) c->fn_warned[c->nfn_warned++] = why;
    rt_log(c, RT_WARNING, "logStatusWarning", "assert (warning) in a function, logged once: %s", why);
}

int rt_allowed(Instance *c, const char *fn, int states) {
    if (!c) return 0;
    running = c;
    if (c->state & states) return 1;
    rt_log(c, RT_ERROR, "logStatusError", "%s: illegal call sequence", fn);
    return 0;
}

void rt_set_state(Instance *c, int state) { c->state = state; }
int rt_state(Instance *c) { return c->state; }
void rt_set_logging(Instance *c, int on) { c->logging_on = on; }
double rt_time(Instance *c) { return c->time; }

static void max_work(casadi_work f, casadi_int *a, casadi_int *r, casadi_int *i, casadi_int *w) {
    casadi_int sa, sr, si, sw;
    f(&sa, &sr, &si, &sw);
    if (sa > *a) *a = sa;
    if (sr > *r) *r = sr;
    if (si > *i) *i = si;
    if (sw > *w) *w = sw;
}

static void *zalloc(size_t n, size_t size) { return calloc(n ? n : 1, size); }

/* strdup, which C99 lacks (the shipped sources build with any C99 compiler) */
static char *copy_string(const char *s) {
    char *copy = malloc(strlen(s) + 1);
    return copy ? strcpy(copy, s) : NULL;
}

Instance *rt_instantiate(const char *name, int is_cs, rt_logger log, void *log_env, int logging_on) {
    Instance *c = zalloc(1, sizeof *c);
    casadi_int sa = 0, sr = 0, si = 0, sw = 0;
    int i, n = MODEL.ny > MODEL.nz ? MODEL.ny : MODEL.nz;
    if (!c) return NULL;
    if (!is_cs && MODEL.ndelay) {  /* the history needs our own integrator's steps (fmus.delays) */
        if (log) log(log_env, RT_ERROR, "logStatusError", "a model with delay() is Co-Simulation only");
        free(c);
        return NULL;
    }
    snprintf(c->name, sizeof c->name, "%s", name ? name : "");
    c->is_cs = is_cs;
    c->log = log;
    c->log_env = log_env;
    c->logging_on = logging_on;
    max_work(gm_resid_work, &sa, &sr, &si, &sw);
    max_work(gm_eval_work, &sa, &sr, &si, &sw);
    max_work(gm_deriv_work, &sa, &sr, &si, &sw);
    max_work(gm_init_work, &sa, &sr, &si, &sw);
    max_work(gm_bind_work, &sa, &sr, &si, &sw);
    max_work(gm_start_work, &sa, &sr, &si, &sw);
    max_work(gm_jac_work, &sa, &sr, &si, &sw);
    max_work(gm_assert_work, &sa, &sr, &si, &sw);
    max_work(gm_event_work, &sa, &sr, &si, &sw);
    max_work(gm_ind_work, &sa, &sr, &si, &sw);
    max_work(gm_sample_work, &sa, &sr, &si, &sw);
    max_work(gm_dstart_work, &sa, &sr, &si, &sw);
    max_work(gm_delay_work, &sa, &sr, &si, &sw);
    max_work(gm_delaytime_work, &sa, &sr, &si, &sw);
    c->arg = zalloc(sa, sizeof *c->arg);
    c->res = zalloc(sr, sizeof *c->res);
    c->iw = zalloc(si, sizeof *c->iw);
    c->w = zalloc(sw, sizeof *c->w);
    c->v = zalloc(MODEL.nvars, sizeof *c->v);
    c->user_set = zalloc(MODEL.nvars, 1);
    c->z = zalloc(MODEL.nz, sizeof *c->z);
    c->dv = zalloc(MODEL.ndv, sizeof *c->dv);
    c->y = zalloc(n, sizeof *c->y);
    c->ytry = zalloc(n, sizeof *c->ytry);
    c->dy = zalloc(n, sizeof *c->dy);
    c->R = zalloc(MODEL.nR > n ? MODEL.nR : n, sizeof *c->R);
    c->J = zalloc((size_t)n * n, sizeof *c->J);
    c->piv = zalloc(n, sizeof *c->piv);
    for (i = 0; i < 7; i++) c->k[i] = zalloc(MODEL.nx, sizeof(double));
    c->xs = zalloc(MODEL.nx, sizeof(double));
    c->xe = zalloc(MODEL.nx, sizeof(double));
    c->x0 = zalloc(MODEL.nx, sizeof(double));
    c->err = zalloc(MODEL.nx, sizeof(double));
    c->jac = zalloc((size_t)MODEL.njac * (MODEL.nx + MODEL.nu), sizeof(double));
    c->W = zalloc((size_t)MODEL.nx * MODEL.nx, sizeof(double));
    c->pivx = zalloc(MODEL.nx, sizeof(int));
    c->ok = zalloc(MODEL.nassert, sizeof(double));
    c->warned = zalloc(MODEL.nassert, 1);
    c->cpre = zalloc(MODEL.ncond, sizeof(double));
    c->cnew = zalloc(MODEL.ncond, sizeof(double));
    c->dnew = zalloc(MODEL.nd, sizeof(double));
    c->xnew = zalloc(MODEL.nx, sizeof(double));
    c->stop = zalloc(MODEL.nterm, sizeof(double));
    c->dT = zalloc(MODEL.ndelay, sizeof(double));
    c->dTmax = zalloc(MODEL.ndelay, sizeof(double));
    c->de = zalloc(MODEL.ndelay, sizeof(double));
    c->xq = zalloc(MODEL.nx, sizeof(double));
    c->uq = zalloc(MODEL.nu, sizeof(double));
    c->flags = zalloc(3 + MODEL.nsample, sizeof(double));
    c->ga = zalloc(MODEL.ng, sizeof(double));
    c->gb = zalloc(MODEL.ng, sizeof(double));
    c->gt = zalloc(MODEL.ng, sizeof(double));
    c->xa = zalloc(MODEL.nx, sizeof(double));
    c->m = zalloc(MODEL.ng, sizeof(double));
    c->mprev = zalloc(MODEL.ng, sizeof(double));
    c->ipre = zalloc(MODEL.ndin, sizeof(double));
    c->k0a = zalloc(MODEL.nx, sizeof(double));
    c->xhi = zalloc(MODEL.nx, sizeof(double));
    c->s_start = zalloc(MODEL.nsample, sizeof(double));
    c->s_interval = zalloc(MODEL.nsample, sizeof(double));
    c->s_count = zalloc(MODEL.nsample, sizeof(double));
    c->du = zalloc(MODEL.nu, sizeof(double));
    c->ut = zalloc(MODEL.nu, sizeof(double));
    c->strings = zalloc(MODEL.nstr, sizeof *c->strings);
    rt_reset(c);
    return c;
}

void rt_free(Instance *c) {
    int i;
    if (!c) return;
    free((void *)c->arg); free(c->res); free(c->iw); free(c->w); free(c->v); free(c->user_set);
    free(c->z); free(c->dv); free(c->y); free(c->ytry); free(c->dy); free(c->R); free(c->J);
    free(c->piv);
    for (i = 0; i < 7; i++) free(c->k[i]);
    free(c->xs); free(c->xe); free(c->x0); free(c->err); free(c->jac); free(c->W); free(c->pivx);
    free(c->ok); free(c->warned); free(c->fn_warned);
    free(c->cpre); free(c->cnew); free(c->dnew); free(c->xnew); free(c->flags); free(c->ga); free(c->gb);
    free(c->gt); free(c->m); free(c->mprev); free(c->ipre); free(c->xa); free(c->k0a); free(c->xhi); free(c->s_start); free(c->s_interval); free(c->s_count);
    free(c->du); free(c->ut); free(c->stop);
    free(c->hist); free(c->dT); free(c->dTmax); free(c->de); free(c->xq); free(c->uq);
    for (i = 0; i < MODEL.nstr; i++) free(c->strings[i]);
    free(c->strings);
    if (running == c) running = NULL;
    free(c);
}

int rt_reset(Instance *c) {
    int i;
    for (i = 0; i < MODEL.nvars; i++) c->v[i] = MODEL.start[i];
    for (i = 0; i < MODEL.nstr; i++) {
        free(c->strings[i]);
        c->strings[i] = copy_string(MODEL.str_start[i]);
    }
    memset(c->user_set, 0, MODEL.nvars);
    memset(c->warned, 0, MODEL.nassert ? MODEL.nassert : 1);
    c->nfn_warned = 0;
    memset(c->cpre, 0, sizeof(double) * (MODEL.ncond ? MODEL.ncond : 1));
    memset(c->s_count, 0, sizeof(double) * (MODEL.nsample ? MODEL.nsample : 1));
    memset(c->mprev, 0, sizeof(double) * (MODEL.ng ? MODEL.ng : 1));
    memset(c->z, 0, sizeof(double) * (MODEL.nz ? MODEL.nz : 1));
    memset(c->du, 0, sizeof(double) * (MODEL.nu ? MODEL.nu : 1));
    c->slopes = 0;
    c->stop_requested = 0;
    c->nhist = 0;
    c->warned_delay = 0;
    c->time = c->t_u = MODEL.start_time;
    c->tolerance = MODEL.tolerance;
    c->h_next = 0.0;
    c->stiff = 0;
    c->dirty = 1;
    c->initialized = 0;
    c->state = ST_INSTANTIATED;
    return RT_OK;
}

int rt_setup(Instance *c, int tolerance_defined, double tolerance, double start_time,
             int stop_defined, double stop_time) {
    (void)stop_defined; (void)stop_time;
    if (tolerance_defined && tolerance > 0) c->tolerance = tolerance;
    c->time = start_time;
    c->t_u = start_time;
    return RT_OK;
}

/* ---- CasADi calls ------------------------------------------------------------------- */

/* ---- dense linear algebra and Newton ------------------------------------------------- */

static int lu_factor(double *A, int n, int *piv) {  /* column-major, partial pivoting */
    int i, j, k;
    for (k = 0; k < n; k++) {
        int p = k;
        double big = fabs(A[k + k * n]);
        for (i = k + 1; i < n; i++)
            if (fabs(A[i + k * n]) > big) { big = fabs(A[i + k * n]); p = i; }
        piv[k] = p;
        if (big == 0.0 || !isfinite(big)) return -1;
        if (p != k)
            for (j = 0; j < n; j++) { double t = A[k + j * n]; A[k + j * n] = A[p + j * n]; A[p + j * n] = t; }
        for (i = k + 1; i < n; i++) {
            A[i + k * n] /= A[k + k * n];
            for (j = k + 1; j < n; j++) A[i + j * n] -= A[i + k * n] * A[k + j * n];
        }
    }
    return 0;
}

static void lu_solve(const double *A, int n, const int *piv, double *b) {
    int i, j;
    for (i = 0; i < n; i++) { double t = b[i]; b[i] = b[piv[i]]; b[piv[i]] = t; }
    for (i = 0; i < n; i++) for (j = 0; j < i; j++) b[i] -= A[i + j * n] * b[j];
    for (i = n - 1; i >= 0; i--) {
        for (j = i + 1; j < n; j++) b[i] -= A[i + j * n] * b[j];
        b[i] /= A[i + i * n];
    }
}

static double inf_norm(const double *a, int n) {
    double m = 0;
    int i;
    for (i = 0; i < n; i++) {
        if (!isfinite(a[i])) return INFINITY;
        if (fabs(a[i]) > m) m = fabs(a[i]);
    }
    return m;
}

/* Residual of the system being solved: loop residuals (init = 0) or initial equations
 * plus loop residuals (init = 1), at unknowns y (init: free states, fixed=false parameters, loop
 * unknowns), written to R (and J if J != NULL). */
static int residual(Instance *c, int init, double t, const double *x, const double *y, double *R, double *J) {
    int i, nf = init ? MODEL.nfree : 0, np = init ? MODEL.npfree : 0;
    double *xs = c->x0;
    memcpy(xs, x, sizeof(double) * MODEL.nx);
    for (i = 0; i < nf; i++) xs[MODEL.x_free[i]] = y[i];
    for (i = 0; i < np; i++) c->v[OFF_P + MODEL.p_free[i]] = y[nf + i];
    memcpy(c->z, y + nf + np, sizeof(double) * MODEL.nz);
    point_args(c, &t, xs);
    c->res[0] = R;
    c->res[1] = J;
    return (init ? gm_init : gm_resid)(c->arg, c->res, c->iw, c->w, 0);
}

/* Damped Newton on n unknowns y (in place). Returns RT_OK, or RT_ERROR with a message. */
static int newton(Instance *c, int init, double t, double *x, double *y, int n, int nR) {
    int it, i;
    double norm, trial_norm, lambda, scale;
    if (n == 0) return RT_OK;
    if (residual(c, init, t, x, y, c->R, c->J)) return fail(c, RT_ERROR, "residual evaluation failed");
    norm = inf_norm(c->R, nR);
    for (it = 0; it < NEWTON_MAX_ITER; it++) {
        scale = 1.0 + inf_norm(y, n);
        if (norm <= NEWTON_TOL * scale) return RT_OK;
        if (lu_factor(c->J, n, c->piv)) break;
        for (i = 0; i < n; i++) c->dy[i] = -c->R[i];
        lu_solve(c->J, n, c->piv, c->dy);
        for (lambda = 1.0; lambda > 1e-4; lambda *= 0.5) {
            for (i = 0; i < n; i++) c->ytry[i] = y[i] + lambda * c->dy[i];
            if (residual(c, init, t, x, c->ytry, c->R, NULL)) return fail(c, RT_ERROR, "residual evaluation failed");
            trial_norm = inf_norm(c->R, nR);
            if (trial_norm < (1.0 - 1e-4 * lambda) * norm) break;
        }
        if (lambda <= 1e-4) { /* no decrease: converged to round-off, or stuck */
            if (inf_norm(c->dy, n) <= 1e-12 * scale && norm <= 1e-8 * scale) return RT_OK;
            break;
        }
        memcpy(y, c->ytry, sizeof(double) * n);
        norm = trial_norm;
        if (residual(c, init, t, x, y, c->R, c->J)) return fail(c, RT_ERROR, "residual evaluation failed");
    }
    if (norm <= NEWTON_TOL * (1.0 + inf_norm(y, n))) return RT_OK;
    if (init)
        return fail(c, RT_ERROR, "initialization: Newton did not converge at t=%g (|residual| = %g after %d iterations)",
                    t, norm, it);
    return fail(c, RT_ERROR, "nonlinear algebraic loop in %s%s did not converge at t=%g (|residual| = %g after %d iterations)",
                MODEL.nz ? MODEL.z_names[0] : "?", MODEL.nz > 1 ? ", ..." : "", t, norm, it);
}

/* Solve the loops at (t, x) and evaluate derivatives into dx (and w, dv into v / c->dv). */
static int evaluate(Instance *c, double t, const double *x, double *dx, int all) {
    if (MODEL.nz) {  /* most models have no algebraic loop: nothing to solve on this hot path */
        int status;
        memcpy(c->y, c->z, sizeof(double) * MODEL.nz);
        status = newton(c, 0, t, (double *)x, c->y, MODEL.nz, MODEL.nz);
        if (status != RT_OK) return status;
        memcpy(c->z, c->y, sizeof(double) * MODEL.nz);
    }
    point_args(c, &t, x);
    c->res[0] = dx;
    c->res[1] = c->v + OFF_W;
    c->res[2] = c->dv;
    if ((all ? gm_eval : gm_deriv)(c->arg, c->res, c->iw, c->w, 0)) return fail(c, RT_ERROR, "model evaluation failed");
    return RT_OK;
}

static int update(Instance *c) {
    int status;
    if (!c->dirty) return RT_OK;
    status = evaluate(c, c->time, c->v + OFF_X, c->v + OFF_DX, 1);
    if (status == RT_OK) c->dirty = 0;
    return status;
}

/* Asserts at (t, x) with the loops already solved there (c->z): a violated error-level assert
 * is an error naming its file:line; a warning-level one is logged once per violation. */
static int check_asserts(Instance *c, double t, const double *x) {
    int i;
    if (MODEL.nassert == 0) return RT_OK;
    point_args(c, &t, x);
    c->res[0] = c->ok;
    if (gm_assert(c->arg, c->res, c->iw, c->w, 0)) return fail(c, RT_ERROR, "assert evaluation failed");
    for (i = 0; i < MODEL.nassert; i++) {
        if (c->ok[i] != 0) { c->warned[i] = 0; continue; }
        if (!MODEL.assert_warning[i]) return fail(c, RT_ERROR, "assert failed at t=%.10g: %s", t, MODEL.assert_text[i]);
        if (!c->warned[i]) rt_log(c, RT_WARNING, "logStatusWarning", "assert (warning) at t=%.10g: %s", t, MODEL.assert_text[i]);
        c->warned[i] = 1;
    }
    return RT_OK;
}

/* An accepted point: the model evaluated there, its asserts checked. */
static int accepted_point(Instance *c) {
    int status = update(c);
    return status == RT_OK ? check_asserts(c, c->time, c->v + OFF_X) : status;
}

/* The current point into the delay history (the model evaluated there first). */
static int record_here(Instance *c) {
    int status = update(c);
    if (status == RT_OK && record(c, c->time, c->v + OFF_X, c->v + OFF_DX) != RT_OK)
        status = fail(c, RT_FATAL, "delay(): out of memory for the history");
    return status;
}

/* Model Exchange: the importer accepted its step, the point goes into the delay history. */
int rt_completed_step(Instance *c) {
    int status = accepted_point(c);
    return status == RT_OK ? record_here(c) : status;
}

/* ---- events ------------------------------------------------------------------------ */

/* Event indicators at (t, x) with the loops solved there, into g (relation i holds where g[i] > 0). */
static int indicators(Instance *c, double t, const double *x, double *g) {
    if (MODEL.ng == 0) return RT_OK;
    point_args(c, &t, x);
    c->res[0] = g;
    return gm_ind(c->arg, c->res, c->iw, c->w, 0) ? fail(c, RT_ERROR, "event indicator evaluation failed") : RT_OK;
}

/* Whether relation i holds where its indicator is g: as written, so at zero for >= and <= only. */
static int holds(int i, double g) { return g > 0 || (g == 0 && MODEL.relation_weak[i]); }

/* The side of zero an integrator sees indicator i on: at zero, the side of its relation's value since
 * the last event. So the relation changes only where its indicator changes sign (an integrator stops
 * past the crossing, where the relation as written has its new value), and an indicator that starts
 * at zero is not a crossing, nor one that stays there (a stuck v = 0 for v > 0). */
static int side(Instance *c, int i, double g) { return g > 0 || (g == 0 && c->mprev[i] != 0); }

/* The first indicator whose relation changed between ga and gb, or -1. */
static int crossed(Instance *c, const double *ga, const double *gb) {
    int i;
    for (i = 0; i < MODEL.ng; i++) if (side(c, i, ga[i]) != side(c, i, gb[i])) return i;
    return -1;
}

/* A relation whose value as written at indicators g is not its value since the last event: an event
 * is due here (an input set at a communication point changed it, or it switches exactly at one). */
static int relation_flipped(Instance *c, const double *g) {
    int i;
    for (i = 0; i < MODEL.ng; i++) if (holds(i, g[i]) != (c->mprev[i] != 0)) return 1;
    return 0;
}

static double sample_time(Instance *c, int k) { return c->s_start[k] + c->s_count[k] * c->s_interval[k]; }

static double eps_time(double t) { return 1e-10 * (1.0 + fabs(t)); }

/* The earliest sample() instant still to come (INFINITY if none). */
static double next_sample(Instance *c) {
    double next = INFINITY;
    int k;
    for (k = 0; k < MODEL.nsample; k++) if (sample_time(c, k) < next) next = sample_time(c, k);
    return next;
}

/* Raise the flags of the samples due at c->time and move their counters past it. */
static int due_samples(Instance *c) {
    int k, due = 0;
    for (k = 0; k < MODEL.nsample; k++) {
        c->flags[3 + k] = 0;
        while (sample_time(c, k) <= c->time + eps_time(c->time)) {
            if (fabs(sample_time(c, k) - c->time) <= eps_time(c->time)) { c->flags[3 + k] = 1; due = 1; }
            c->s_count[k] += 1;
        }
    }
    return due;
}

/* Relation values for the event iteration: as written at the current point. */
static int relation_modes(Instance *c) {
    int i, status = indicators(c, c->time, c->v + OFF_X, c->gt);
    for (i = 0; i < MODEL.ng && status == RT_OK; i++) c->m[i] = holds(i, c->gt[i]);
    return status;
}

static int event_call(Instance *c) {
    point_args(c, &c->time, c->v + OFF_X);
    c->arg[6] = c->cpre;
    c->arg[7] = c->flags;
    c->arg[8] = c->m;
    c->arg[9] = c->mprev;
    c->arg[10] = c->ipre;
    c->res[0] = c->dnew;
    c->res[1] = c->xnew;
    c->res[2] = c->cnew;
    c->res[3] = c->stop;
    return gm_event(c->arg, c->res, c->iw, c->w, 0) ? fail(c, RT_ERROR, "event evaluation failed") : RT_OK;
}

/* The terminate() calls that ran in this iteration: the simulation ends, and their messages are
 * logged whatever the logging setting, as the reason it ends. */
static void note_terminations(Instance *c) {
    char msg[1024];
    int i;
    for (i = 0; i < MODEL.nterm; i++) {
        if (c->stop[i] == 0) continue;
        c->stop_requested = 1;
        snprintf(msg, sizeof msg, "terminate() at t=%.10g: %s", c->time, MODEL.terminate_text[i]);
        if (c->log) c->log(c->log_env, RT_OK, "logEvents", msg);
    }
}

int rt_terminate_requested(Instance *c) { return c->stop_requested; }

int rt_inputs_pending(Instance *c) {
    int k;
    for (k = 0; k < MODEL.ndin; k++) if (c->ipre[k] != c->v[OFF_D + MODEL.din_slot[k]]) return 1;
    return 0;
}

/* The Integer and Boolean inputs as this iteration saw them become their pre() for the next; whether
 * one was new (another iteration is due, in which pre() equals the value). */
static int inputs_seen(Instance *c) {
    int k, changed = rt_inputs_pending(c);
    for (k = 0; k < MODEL.ndin; k++) c->ipre[k] = c->v[OFF_D + MODEL.din_slot[k]];
    return changed;
}

/* One event at c->time: iterate the discrete part until discrete values, when-conditions and
 * states (reinit) stop changing. The sample and terminal flags are set by the caller;
 * init = initialization. */
static int event_iteration(Instance *c, int init) {
    const int nd = MODEL.nd, nc = MODEL.ncond, nx = MODEL.nx;
    double *d = c->v + OFF_D, *x = c->v + OFF_X;
    int it, i, changed = 1, status;
    c->flags[0] = init;
    c->flags[1] = init;
    for (it = 0; it < 100 && changed; it++) {
        if ((status = update(c)) != RT_OK) return status;
        if ((status = relation_modes(c)) != RT_OK) return status;
        if ((status = event_call(c)) != RT_OK) return status;
        note_terminations(c);
        changed = inputs_seen(c);
        for (i = 0; i < nd; i++) if (c->dnew[i] != d[i]) changed = 1;
        for (i = 0; i < nc; i++) if (c->cnew[i] != c->cpre[i]) changed = 1;
        for (i = 0; i < nx; i++) if (c->xnew[i] != x[i]) { changed = 1; c->reinit = 1; }
        memcpy(d, c->dnew, sizeof(double) * nd);
        memcpy(x, c->xnew, sizeof(double) * nx);
        memcpy(c->cpre, c->cnew, sizeof(double) * nc);
        c->flags[1] = 0;
        c->dirty = 1;
    }
    if (changed) return fail(c, RT_ERROR, "event iteration at t=%g did not converge in 100 iterations", c->time);
    /* after the event initial() and sample() are false: the conditions read again without them */
    memset(c->flags, 0, sizeof(double) * (3 + MODEL.nsample));
    if ((status = update(c)) != RT_OK) return status;
    if ((status = event_call(c)) != RT_OK) return status;
    memcpy(c->cpre, c->cnew, sizeof(double) * nc);
    memcpy(c->mprev, c->m, sizeof(double) * MODEL.ng);
    return check_asserts(c, c->time, x);
}

/* terminal(): the last event, when the importer terminates the simulation. */
int rt_terminate(Instance *c) {
    int status = RT_OK;
    if (MODEL.nd || MODEL.ncond) {
        c->flags[2] = 1;
        status = event_iteration(c, 0);
    }
    c->state = ST_TERMINATED;
    return status;
}

/* Indicators at c->time (the loops solved there) into g. */
static int indicators_now(Instance *c, double *g) {
    int status = update(c);
    return status == RT_OK ? indicators(c, c->time, c->v + OFF_X, g) : status;
}

/* The indicators for the importer: one exactly at zero moved to the side() it is on, by a margin no
 * tolerance sees (root finders such as CVODE's ignore an indicator that is zero where they start:
 * floor(4*time) at t = 0). */
int rt_event_indicators(Instance *c, double *g, size_t n) {
    int i, status;
    if (n != (size_t)MODEL.ng) return fail(c, RT_ERROR, "expected %d event indicators, got %zu", MODEL.ng, n);
    if ((status = indicators_now(c, g)) != RT_OK) return status;
    for (i = 0; i < MODEL.ng; i++) if (g[i] == 0) g[i] = side(c, i, 0) ? 1e-300 : -1e-300;
    return RT_OK;
}

int rt_event_update(Instance *c, int *states_changed, int *next_defined, double *next_time) {
    int status;
    c->reinit = 0;
    due_samples(c);
    status = record_here(c);
    if (status == RT_OK) status = event_iteration(c, 0);
    if (status == RT_OK) status = record_here(c);
    *states_changed = c->reinit;
    *next_time = next_sample(c);
    *next_defined = isfinite(*next_time);
    if (!*next_defined) *next_time = 0;
    return status;
}

/* Samples from the parameters, and the initialization event at the start time. */
static int initial_event(Instance *c) {
    int k;
    if (MODEL.nsample) {
        c->arg[0] = c->v + OFF_P;
        c->res[0] = c->s_start;
        c->res[1] = c->s_interval;
        if (gm_sample(c->arg, c->res, c->iw, c->w, 0)) return fail(c, RT_ERROR, "sample() evaluation failed");
        for (k = 0; k < MODEL.nsample; k++) {
            if (!(c->s_interval[k] > 0)) return fail(c, RT_ERROR, "sample(%g, %g): the interval must be positive", c->s_start[k], c->s_interval[k]);
            c->s_count[k] = c->s_start[k] < c->time ? ceil((c->time - c->s_start[k]) / c->s_interval[k] - 1e-9) : 0;
        }
        due_samples(c);
    }
    c->reinit = 0;
    inputs_seen(c);  /* at initialization pre() of an input is its value */
    return event_iteration(c, 1);
}

/* ---- initialization ------------------------------------------------------------------ */

/* Dependent parameters from the independent ones. */
static int bind_parameters(Instance *c) {
    double *tmp = malloc(sizeof(double) * (MODEL.np ? MODEL.np : 1));
    int failed;
    c->arg[0] = c->v + OFF_P;
    c->res[0] = tmp;
    failed = !tmp || gm_bind(c->arg, c->res, c->iw, c->w, 0);
    if (!failed) memcpy(c->v + OFF_P, tmp, sizeof(double) * MODEL.np);
    free(tmp);
    return failed ? fail(c, RT_ERROR, "parameter binding failed") : RT_OK;
}

/* The delay times from the parameters: the longest step (the shortest delay) and how far back the history goes. */
static int delay_times(Instance *c) {
    int k;
    c->nhist = 0;
    c->delay_cap = INFINITY;
    c->delay_span = 0;
    if (!MODEL.ndelay) return RT_OK;
    c->arg[0] = c->v + OFF_P;
    c->res[0] = c->dT;
    c->res[1] = c->dTmax;
    if (gm_delaytime(c->arg, c->res, c->iw, c->w, 0)) return fail(c, RT_ERROR, "delay time evaluation failed");
    for (k = 0; k < MODEL.ndelay; k++) {
        if (!(c->dT[k] > 0)) return fail(c, RT_ERROR, "delay(): the delay time %g must be positive", c->dT[k]);
        if (c->dT[k] > c->dTmax[k]) return fail(c, RT_ERROR, "delay(): the delay time %g exceeds delayMax %g", c->dT[k], c->dTmax[k]);
        c->delay_cap = fmin(c->delay_cap, c->dT[k]);
        c->delay_span = fmax(c->delay_span, c->dTmax[k]);
    }
    return RT_OK;
}

/* The relations' modes (their hidden Booleans in d) set to the relations as written at the current
 * point, the loops taken as they are; *changed = 1 if one moved. */
static int literal_modes(Instance *c, int *changed) {
    int i, status = relation_modes(c);
    *changed = 0;
    for (i = 0; i < MODEL.ng && status == RT_OK; i++) {
        double *mode = c->v + OFF_D + MODEL.relation_mode[i];
        if (MODEL.relation_mode[i] < 0 || *mode == c->m[i]) continue;
        *mode = c->m[i];
        *changed = 1;
    }
    return status;
}

static int initialize(Instance *c) {
    int i, status, pass, changed, nf = MODEL.nfree, np = MODEL.npfree;
    if ((status = bind_parameters(c)) != RT_OK) return status;
    if ((status = delay_times(c)) != RT_OK) return status;
    /* parameter-bound state starts and loop guesses */
    {
        double *xs = malloc(sizeof(double) * (MODEL.nx ? MODEL.nx : 1));
        c->arg[0] = c->v + OFF_P;
        c->res[0] = xs;
        c->res[1] = c->initialized ? NULL : c->z;
        if (gm_start(c->arg, c->res, c->iw, c->w, 0)) { free(xs); return fail(c, RT_ERROR, "start values failed"); }
        for (i = 0; i < MODEL.nparam_start; i++) {
            int k = MODEL.param_start[i];
            if (!c->user_set[OFF_X + k]) c->v[OFF_X + k] = xs[k];
        }
        free(xs);
    }
    /* discrete variables start from their (parameter-bound) start values; the inputs keep theirs */
    for (i = 0; i < MODEL.ndin; i++) c->ipre[i] = c->v[OFF_D + MODEL.din_slot[i]];
    c->arg[0] = c->v + OFF_P;
    c->res[0] = c->v + OFF_D;
    if (gm_dstart(c->arg, c->res, c->iw, c->w, 0)) return fail(c, RT_ERROR, "discrete start values failed");
    for (i = 0; i < MODEL.ndin; i++) c->v[OFF_D + MODEL.din_slot[i]] = c->ipre[i];
    c->initialized = 1;
    /* initial equations: Newton over (free states, fixed=false parameters, loop unknowns); the
     * parameters bound to those then follow them. The relations are read through their modes: these
     * start as the relations at the start point, and the solve is repeated until they hold at its result */
    for (pass = 0;; pass++) {
        if ((status = literal_modes(c, &changed)) != RT_OK) return status;
        if (nf + np == 0 || (pass > 0 && !changed)) break;
        if (pass == 10) return fail(c, RT_ERROR, "initialization: the relations did not settle in 10 solves");
        for (i = 0; i < nf; i++) c->y[i] = c->v[OFF_X + MODEL.x_free[i]];
        for (i = 0; i < np; i++) c->y[nf + i] = c->v[OFF_P + MODEL.p_free[i]];
        memcpy(c->y + nf + np, c->z, sizeof(double) * MODEL.nz);
        status = newton(c, 1, c->time, c->v + OFF_X, c->y, MODEL.ny, MODEL.nR);
        if (status != RT_OK) return status;
        for (i = 0; i < nf; i++) c->v[OFF_X + MODEL.x_free[i]] = c->y[i];
        for (i = 0; i < np; i++) c->v[OFF_P + MODEL.p_free[i]] = c->y[nf + i];
        memcpy(c->z, c->y + nf + np, sizeof(double) * MODEL.nz);
        if (np && (status = bind_parameters(c)) != RT_OK) return status;
    }
    c->dirty = 1;
    return accepted_point(c);
}

int rt_enter_init(Instance *c) {
    c->state = ST_INIT;
    c->dirty = 1;
    return RT_OK;
}

int rt_exit_init(Instance *c) {
    int status = initialize(c);
    if (status == RT_OK) status = initial_event(c);
    if (status == RT_OK) status = record_here(c);  /* the start of the delay history */
    if (status != RT_OK) return status;
    c->state = c->is_cs ? ST_STEP : ST_EVENT;
    return RT_OK;
}

/* ---- get / set ----------------------------------------------------------------------- */

/* Co-Simulation: the value of a companion input der(u) is u's slope inside the step. */
static void set_slope_of_companion(Instance *c, int j, double value) {
    int i;
    for (i = 0; i < MODEL.nu; i++)
        if (MODEL.input_companion[i] == j) {
            c->du[i] = value;
            c->slopes = c->slopes || value != 0;
        }
}

int rt_get(Instance *c, const unsigned int *vr, size_t n, double *value) {
    size_t i;
    int status = RT_OK;
    for (i = 0; i < n; i++)
        if (vr[i] > (unsigned)MODEL.nvars) return fail(c, RT_ERROR, "get: unknown value reference %u", vr[i]);
    if (c->state == ST_INIT && c->dirty) status = initialize(c);
    else if (c->state & (ST_EVENT | ST_CONT | ST_STEP | ST_TERMINATED)) status = update(c);
    if (status != RT_OK) return status;
    /* vr == nvars is the independent variable (time) of FMI 3 */
    for (i = 0; i < n; i++) value[i] = vr[i] == (unsigned)MODEL.nvars ? c->time : c->v[vr[i]];
    return RT_OK;
}

int rt_set(Instance *c, const unsigned int *vr, size_t n, const double *value, int type) {
    static const char *const type_name[] = {"Real", "Integer", "Boolean"};
    size_t i;
    for (i = 0; i < n; i++) {
        unsigned int r = vr[i];
        int kind;
        if (r >= (unsigned)MODEL.nvars) return fail(c, RT_ERROR, "set: unknown value reference %u", r);
        if (MODEL.types[r] != type)
            return fail(c, RT_ERROR, "variable %s is a %s: it cannot be set as a %s", MODEL.names[r],
                        type_name[MODEL.types[r]], type_name[type]);
        kind = MODEL.settable[r];
        if (kind == 0)
            return fail(c, RT_ERROR, "variable %s cannot be set (it is computed by the model)", MODEL.names[r]);
        if ((kind == 1 || kind == 2) && !(c->state & (ST_INSTANTIATED | ST_INIT)))
            return fail(c, RT_ERROR, "%s %s can only be set before initialization ends",
                        kind == 1 ? "parameter" : "state start", MODEL.names[r]);
        if (kind == 4 && c->state == ST_CONT)  /* FMI 2.0.4 3.2.3, FMI 3 3.2.3: discrete inputs change at events */
            return fail(c, RT_ERROR, "discrete input %s cannot be set in continuous-time mode: enter event mode first",
                        MODEL.names[r]);
        c->v[r] = value[i];
        c->user_set[r] = 1;
        if (c->is_cs && kind == 3) set_slope_of_companion(c, (int)r - OFF_U, value[i]);
    }
    c->dirty = 1;
    return RT_OK;
}

/* Index of the String parameter of value reference r, or -1. */
static int string_index(unsigned int r) {
    return r > (unsigned)MODEL.nvars && r - MODEL.nvars - 1 < (unsigned)MODEL.nstr ? (int)(r - MODEL.nvars - 1) : -1;
}

int rt_get_strings(Instance *c, const unsigned int *vr, size_t n, const char **value) {
    size_t i;
    for (i = 0; i < n; i++)
        if (string_index(vr[i]) < 0) return fail(c, RT_ERROR, "getString: unknown value reference %u", vr[i]);
    for (i = 0; i < n; i++) value[i] = c->strings[string_index(vr[i])];
    return RT_OK;
}

int rt_set_strings(Instance *c, const unsigned int *vr, size_t n, const char *const *value) {
    size_t i;
    for (i = 0; i < n; i++) {
        int k = string_index(vr[i]);
        char *copy;
        if (k < 0) return fail(c, RT_ERROR, "setString: unknown value reference %u", vr[i]);
        if (MODEL.str_constant[k])
            return fail(c, RT_ERROR, "%s is a constant of this FMU: a comparison of its value decided the equations "
                        "when the model was compiled", MODEL.str_names[k]);
        if (!(c->state & (ST_INSTANTIATED | ST_INIT)))
            return fail(c, RT_ERROR, "parameter %s can only be set before initialization ends", MODEL.str_names[k]);
        copy = copy_string(value[i] ? value[i] : "");
        if (!copy) return fail(c, RT_ERROR, "setString: out of memory");
        free(c->strings[k]);
        c->strings[k] = copy;
    }
    return RT_OK;
}

int rt_set_input_derivatives(Instance *c, const unsigned int *vr, size_t n, const int *order, const double *value) {
    size_t k;
    for (k = 0; k < n; k++) {
        int i = (int)vr[k] - OFF_U;
        if (vr[k] >= (unsigned)MODEL.nvars || MODEL.settable[vr[k]] != 3)
            return fail(c, RT_ERROR, "setRealInputDerivatives: value reference %u is not an input", vr[k]);
        if (order[k] != 1)
            return fail(c, RT_ERROR, "setRealInputDerivatives: order %d of %s: inputs are extrapolated linearly, "
                        "only order 1 is supported", order[k], MODEL.names[vr[k]]);
        c->du[i] = value[k];
        if (MODEL.input_companion[i] >= 0) c->v[OFF_U + MODEL.input_companion[i]] = value[k];
        c->slopes = c->slopes || value[k] != 0;
    }
    c->dirty = 1;
    return RT_OK;
}

/* ---- Model Exchange ------------------------------------------------------------------ */

int rt_set_time(Instance *c, double t) { c->time = t; c->dirty = 1; return RT_OK; }

int rt_set_states(Instance *c, const double *x, size_t n) {
    if (n != (size_t)MODEL.nx) return fail(c, RT_ERROR, "expected %d states, got %zu", MODEL.nx, n);
    memcpy(c->v + OFF_X, x, sizeof(double) * n);
    c->dirty = 1;
    return RT_OK;
}

int rt_get_states(Instance *c, double *x, size_t n) {
    if (n != (size_t)MODEL.nx) return fail(c, RT_ERROR, "expected %d states, got %zu", MODEL.nx, n);
    memcpy(x, c->v + OFF_X, sizeof(double) * n);
    return RT_OK;
}

int rt_get_derivatives(Instance *c, double *dx, size_t n) {
    int status;
    if (n != (size_t)MODEL.nx) return fail(c, RT_ERROR, "expected %d derivatives, got %zu", MODEL.nx, n);
    status = update(c);
    if (status != RT_OK) return status;
    memcpy(dx, c->v + OFF_DX, sizeof(double) * n);
    return RT_OK;
}

int rt_get_nominals(Instance *c, double *x, size_t n) {
    (void)c;
    memcpy(x, MODEL.nominal_x, sizeof(double) * n);
    return RT_OK;
}

int rt_directional(Instance *c, const unsigned int *unknowns, size_t nu, const unsigned int *knowns, size_t nk,
                   const double *seed, double *sensitivity) {
    const int ncol = MODEL.nx + MODEL.nu;
    double *J;
    int *col, status = update(c);
    size_t i, j;
    if (status != RT_OK) return status;
    J = malloc(sizeof(double) * (MODEL.njac * ncol ? MODEL.njac * ncol : 1));
    col = malloc(sizeof(int) * (nk ? nk : 1));
    if (!J || !col) { free(J); free(col); return fail(c, RT_FATAL, "out of memory"); }
    for (j = 0; j < nk; j++) {
        unsigned int k = knowns[j];
        if (k >= (unsigned)OFF_X && k < (unsigned)OFF_DX) col[j] = k - OFF_X;
        else if (k >= (unsigned)OFF_U && k < (unsigned)OFF_W) col[j] = MODEL.nx + k - OFF_U;
        else { free(J); free(col); return fail(c, RT_ERROR, "directional derivative: %s is not a state or input", k < (unsigned)MODEL.nvars ? MODEL.names[k] : "?"); }
    }
    point_args(c, &c->time, c->v + OFF_X);
    c->res[0] = J;
    if (gm_jac(c->arg, c->res, c->iw, c->w, 0)) { free(J); free(col); return fail(c, RT_ERROR, "Jacobian evaluation failed"); }
    for (i = 0; i < nu; i++) {
        int row = -1, r;
        for (r = 0; r < MODEL.njac; r++) if ((unsigned)MODEL.jac_rows[r] == unknowns[i]) { row = r; break; }
        if (row < 0) { free(J); free(col); return fail(c, RT_ERROR, "directional derivative: %s is not a derivative or output", unknowns[i] < (unsigned)MODEL.nvars ? MODEL.names[unknowns[i]] : "?"); }
        sensitivity[i] = 0;
        for (j = 0; j < nk; j++) sensitivity[i] += J[row + (size_t)col[j] * MODEL.njac] * seed[j];
    }
    free(J);
    free(col);
    return RT_OK;
}

/* ---- Co-Simulation: Dormand-Prince 5(4) with a PI step-size controller ---------------- */

static const double DP_C[7] = {0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1, 1};
static const double DP_A[7][6] = {
    {0},
    {1.0 / 5},
    {3.0 / 40, 9.0 / 40},
    {44.0 / 45, -56.0 / 15, 32.0 / 9},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
    {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}};
static const double DP_E[7] = {71.0 / 57600, 0, -71.0 / 16695, 71.0 / 1920, -17253.0 / 339200, 22.0 / 525, -1.0 / 40};

#define STIFF_STEPS 500  /* internal steps in one doStep that make us call the problem stiff */
#define NOT_DONE 100      /* dopri() gave up early: continue with the Rosenbrock method */

/* Error norm of an embedded estimate e (already scaled by h) between x_old and x_new. */
static double error_norm(Instance *c, const double *e, const double *x_old, const double *x_new) {
    double err = 0;
    int i;
    for (i = 0; i < MODEL.nx; i++) {
        double sc = 1e-3 * c->tolerance * MODEL.nominal_x[i] + c->tolerance * fmax(fabs(x_old[i]), fabs(x_new[i]));
        err += (e[i] / sc) * (e[i] / sc);
    }
    err = sqrt(err / MODEL.nx);
    return isfinite(err) ? err : 1e10;
}

/* The six stages of one Dormand-Prince step of size h from (t, x) with c->k[0] = f(t, x):
 * c->xe is the 5th-order solution and the loops are solved at (t + h, xe) (FSAL). */
static int dp_stages(Instance *c, double t, const double *x, double h) {
    const int n = MODEL.nx;
    double *xe = c->xe;
    int i, j, s, status;
    for (s = 1; s < 7; s++) {
        /* stage by stage over all states (a loop the compiler vectorizes); each xe[i] is still
         * x[i] + (h a_s0) k_0[i] + (h a_s1) k_1[i] + ..., the same operations in the same order */
        memcpy(xe, x, sizeof(double) * n);
        for (j = 0; j < s; j++) {
            const double a = h * DP_A[s][j], *kj = c->k[j];
            for (i = 0; i < n; i++) xe[i] += a * kj[i];
        }
        status = evaluate(c, t + DP_C[s] * h, xe, c->k[s], 0);
        if (status != RT_OK) return status;
    }
    return RT_OK;
}

/* After an accepted step to (t, c->xs): *hit = 1 if a relation changed since c->ga, else the
 * indicators there become the next step's c->ga. */
static int step_crossed(Instance *c, double t, int *hit) {
    int status;
    *hit = 0;
    if (MODEL.ng == 0) return RT_OK;
    if ((status = indicators(c, t, c->xs, c->gb)) != RT_OK) return status;
    if (crossed(c, c->ga, c->gb) >= 0) *hit = 1;
    else memcpy(c->ga, c->gb, sizeof(double) * MODEL.ng);
    return RT_OK;
}

/* A step [ta, ta + h] from c->xa changed a relation (ga -> gb): bisect with Dormand-Prince steps from
 * (ta, xa) for the earliest instant after which one has changed. Leaves the state there in c->xs. */
static int locate_event(Instance *c, double ta, double h, double *t_event) {
    const int n = MODEL.nx;
    double lo = 0, hi = h;
    int it, status;
    memcpy(c->xhi, c->xs, sizeof(double) * n);
    for (it = 0; it < 100 && hi - lo > 1e-13 * (1.0 + fabs(ta)); it++) {
        double mid = 0.5 * (lo + hi);
        memcpy(c->k[0], c->k0a, sizeof(double) * n);
        if ((status = dp_stages(c, ta, c->xa, mid)) != RT_OK) return status;
        if ((status = indicators(c, ta + mid, c->xe, c->gt)) != RT_OK) return status;
        if (crossed(c, c->ga, c->gt) >= 0) { hi = mid; memcpy(c->xhi, c->xe, sizeof(double) * n); }
        else lo = mid;
    }
    memcpy(c->xs, c->xhi, sizeof(double) * n);
    *t_event = ta + hi;
    return RT_OK;
}

/* Dormand-Prince 5(4) with a PI controller, from *t to t_end on c->xs (k[0] = f at start, c->ga the
 * indicators there). Stops early, with *event = 1, right after a relation changes. */
static int dopri(Instance *c, double *t_io, double t_end, int *event) {
    const int n = MODEL.nx;
    double t = *t_io, h = c->h_next > 0 ? c->h_next : t_end - t, err_prev = 1e-4;
    long steps = 0;
    int i, s, status;
    while (t < t_end) {
        double err, factor;
        int last = 0;
        if (++steps > STIFF_STEPS) { *t_io = t; return NOT_DONE; }
        if (h > c->delay_cap) h = c->delay_cap;  /* a delay() reads only recorded points */
        if (t + h >= t_end - 1e-12 * fabs(t_end)) { h = t_end - t; last = 1; }
        memcpy(c->xa, c->xs, sizeof(double) * n);
        memcpy(c->k0a, c->k[0], sizeof(double) * n);
        if ((status = dp_stages(c, t, c->xs, h)) != RT_OK) return status;
        /* xe holds the 5th-order solution (FSAL stage 7); the error estimate h sum_s e_s k_s[i],
         * summed over s in order for each i, as dp_stages does */
        memset(c->err, 0, sizeof(double) * n);
        for (s = 0; s < 7; s++) {
            const double e = DP_E[s], *ks = c->k[s];
            for (i = 0; i < n; i++) c->err[i] += e * ks[i];
        }
        for (i = 0; i < n; i++) c->err[i] *= h;
        err = error_norm(c, c->err, c->xs, c->xe);
        if (err <= 1.0) {
            double ta = t;
            t = last ? t_end : t + h;
            memcpy(c->xs, c->xe, sizeof(double) * n);
            memcpy(c->k[0], c->k[6], sizeof(double) * n);
            if ((status = step_crossed(c, t, event)) != RT_OK) return status;
            if (*event) return locate_event(c, ta, t - ta, t_io);
            status = check_asserts(c, t, c->xs);  /* the loops were last solved at this point (FSAL) */
            if (status == RT_OK && record(c, t, c->xs, c->k[0]) != RT_OK) status = fail(c, RT_FATAL, "delay(): out of memory");
            if (status != RT_OK) { *t_io = t; return status; }
            factor = fmin(5.0, fmax(0.2, 0.9 * pow(err, -0.7 / 5) * pow(err_prev, 0.4 / 5)));
            err_prev = fmax(err, 1e-4);
            if (!last || h * factor > c->h_next) c->h_next = h * factor;
            h *= factor;
        } else {
            h *= fmax(0.1, 0.9 * pow(err, -0.2));
            if (h < 1e-14 * (1.0 + fabs(t))) return fail(c, RT_ERROR, "doStep: step size underflow at t=%g", t);
        }
    }
    *t_io = t;
    return RT_OK;
}

/* df/dx at (t, x) into the n-by-n column-major W (the loops are already solved there). */
static int state_jacobian(Instance *c, double t, const double *x) {
    const int n = MODEL.nx;
    int i, j;
    point_args(c, &t, x);
    c->res[0] = c->jac;
    if (gm_jac(c->arg, c->res, c->iw, c->w, 0)) return fail(c, RT_ERROR, "Jacobian evaluation failed");
    for (j = 0; j < n; j++)      /* rows 0..n-1 of gm_jac are the derivatives, in state order */
        for (i = 0; i < n; i++) c->W[i + j * n] = c->jac[i + (size_t)j * MODEL.njac];
    return RT_OK;
}

/* The Rosenbrock step's own dense output (Shampine & Reichelt's ntrp23s) at ta + s*h from c->xa,
 * with the stages k1 = k[3], k2 = k[4] of that step, into out. */
static void rb_dense(Instance *c, double h, double s, double *out) {
    const double d = 1.0 / (2.0 + sqrt(2.0)), a = s * (1 - s) / (1 - 2 * d), b = s * (s - 2 * d) / (1 - 2 * d);
    int i;
    for (i = 0; i < MODEL.nx; i++) out[i] = c->xa[i] + h * (a * c->k[3][i] + b * c->k[4][i]);
}

/* An accepted Rosenbrock step [ta, ta + h] from c->xa changed a relation (ga -> gb): bisect on the
 * dense output for the earliest instant after which one has changed, as locate_event does for
 * Dormand-Prince (re-stepping would need a Jacobian per trial). Leaves the state there in c->xs. */
static int rb_locate_event(Instance *c, double ta, double h, double *t_event) {
    double lo = 0, hi = 1;
    int it, status;
    for (it = 0; it < 100 && (hi - lo) * h > 1e-13 * (1.0 + fabs(ta)); it++) {
        double mid = 0.5 * (lo + hi);
        rb_dense(c, h, mid, c->xe);
        if ((status = indicators(c, ta + mid * h, c->xe, c->gt)) != RT_OK) return status;
        if (crossed(c, c->ga, c->gt) >= 0) hi = mid; else lo = mid;
    }
    rb_dense(c, h, hi, c->xs);
    *t_event = hi < 1 ? ta + hi * h : ta + h;
    return RT_OK;
}

/* Rosenbrock 2(3) of Shampine & Reichelt (MATLAB ode23s): L-stable, for stiff models.
 * k[0] = f at the start; scratch k[1] F1, k[2] F2, k[3..5] stages, k[6] df/dt.
 * Stops early, with *event = 1, right after a relation changes (c->ga: the indicators at the start). */
static int rosenbrock(Instance *c, double *t_io, double t_end, int *event) {
    const int n = MODEL.nx;
    const double d = 1.0 / (2.0 + sqrt(2.0)), e32 = 6.0 + sqrt(2.0);
    double t = *t_io, h = c->h_next > 0 ? c->h_next : t_end - t;
    double *F0 = c->k[0], *F1 = c->k[1], *F2 = c->k[2], *k1 = c->k[3], *k2 = c->k[4], *k3 = c->k[5], *T = c->k[6];
    long steps = 0;
    int i, j, status;
    while (t < t_end) {
        double err, dt = 1e-7 * (1.0 + fabs(t));
        int last = 0;
        if (++steps > MAX_SUBSTEPS) return fail(c, RT_ERROR, "doStep: more than %ld internal steps at t=%g", MAX_SUBSTEPS, t);
        if (h > c->delay_cap) h = c->delay_cap;
        if (t + h >= t_end - 1e-12 * fabs(t_end)) { h = t_end - t; last = 1; }
        status = evaluate(c, t + dt, c->xs, T, 0);             /* df/dt by a forward difference */
        if (status != RT_OK) return status;
        for (i = 0; i < n; i++) T[i] = (T[i] - F0[i]) / dt;
        status = evaluate(c, t, c->xs, F1, 0);                 /* loops solved at (t, xs) for the Jacobian */
        if (status == RT_OK) status = state_jacobian(c, t, c->xs);
        if (status != RT_OK) return status;
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++) c->W[i + j * n] = (i == j) - h * d * c->W[i + j * n];
        if (lu_factor(c->W, n, c->pivx)) return fail(c, RT_ERROR, "Rosenbrock: singular iteration matrix at t=%g", t);
        for (i = 0; i < n; i++) k1[i] = F0[i] + h * d * T[i];
        lu_solve(c->W, n, c->pivx, k1);
        for (i = 0; i < n; i++) c->xe[i] = c->xs[i] + 0.5 * h * k1[i];
        status = evaluate(c, t + 0.5 * h, c->xe, F1, 0);
        if (status != RT_OK) return status;
        for (i = 0; i < n; i++) k2[i] = F1[i] - k1[i];
        lu_solve(c->W, n, c->pivx, k2);
        for (i = 0; i < n; i++) { k2[i] += k1[i]; c->xe[i] = c->xs[i] + h * k2[i]; }
        status = evaluate(c, t + h, c->xe, F2, 0);
        if (status != RT_OK) return status;
        for (i = 0; i < n; i++) k3[i] = F2[i] - e32 * (k2[i] - F1[i]) - 2.0 * (k1[i] - F0[i]) + h * d * T[i];
        lu_solve(c->W, n, c->pivx, k3);
        for (i = 0; i < n; i++) k3[i] = h / 6.0 * (k1[i] - 2.0 * k2[i] + k3[i]);
        err = error_norm(c, k3, c->xs, c->xe);
        if (err <= 1.0) {
            double factor = fmin(5.0, fmax(0.2, 0.9 * pow(fmax(err, 1e-10), -1.0 / 3))), ta = t;
            t = last ? t_end : t + h;
            memcpy(c->xa, c->xs, sizeof(double) * n);
            memcpy(c->xs, c->xe, sizeof(double) * n);
            memcpy(F0, F2, sizeof(double) * n);
            if ((status = step_crossed(c, t, event)) != RT_OK) return status;
            if (*event) return rb_locate_event(c, ta, t - ta, t_io);
            status = check_asserts(c, t, c->xs);
            if (status == RT_OK && record(c, t, c->xs, F0) != RT_OK) status = fail(c, RT_FATAL, "delay(): out of memory");
            if (status != RT_OK) { *t_io = t; return status; }
            if (!last || h * factor > c->h_next) c->h_next = h * factor;
            h *= factor;
        } else {
            h *= fmax(0.1, 0.9 * pow(err, -1.0 / 3));
            if (h < 1e-14 * (1.0 + fabs(t))) return fail(c, RT_ERROR, "doStep: step size underflow at t=%g", t);
        }
    }
    *t_io = t;
    return RT_OK;
}

/* From c->time towards t_stop: Dormand-Prince 5(4), switching for good to the Rosenbrock method
 * when one call takes more than STIFF_STEPS steps; stops early (*event = 1) where a relation changes.
 * An event is also due at the start (inputs set since the last step changed a relation) and at the end
 * (a relation switching exactly there, >= at zero). */
static int integrate(Instance *c, double t_stop, int *event) {
    double t = c->time;
    int status;
    *event = 0;
    if (MODEL.nx == 0) {  /* indicators depend on time alone: bisect on time */
        double lo = t, hi = t_stop;
        if ((status = indicators_now(c, c->ga)) != RT_OK) return status;
        if ((*event = relation_flipped(c, c->ga))) return RT_OK;
        c->time = t_stop; c->dirty = 1;
        if ((status = indicators_now(c, c->gb)) != RT_OK) return status;
        if (crossed(c, c->ga, c->gb) < 0) { *event = relation_flipped(c, c->gb); return RT_OK; }
        while (hi - lo > 1e-13 * (1.0 + fabs(lo))) {
            c->time = 0.5 * (lo + hi); c->dirty = 1;
            if ((status = indicators_now(c, c->gt)) != RT_OK) return status;
            if (crossed(c, c->ga, c->gt) >= 0) hi = c->time; else lo = c->time;
        }
        c->time = hi; c->dirty = 1;
        *event = 1;
        return RT_OK;
    }
    memcpy(c->xs, c->v + OFF_X, sizeof(double) * MODEL.nx);
    status = evaluate(c, t, c->xs, c->k[0], 0);
    if (status == RT_OK) status = indicators(c, t, c->xs, c->ga);
    if (status != RT_OK) return status;
    if ((*event = relation_flipped(c, c->ga))) return RT_OK;
    if (!c->stiff) {
        status = dopri(c, &t, t_stop, event);
        if (status == NOT_DONE) {  /* no relation changed up to t: c->ga holds the indicators there */
            c->stiff = 1;
            rt_log(c, RT_OK, "logAll", "t=%g: more than %d Dormand-Prince steps in one doStep, the model is stiff: "
                   "switching to the Rosenbrock method", t, STIFF_STEPS);
            status = evaluate(c, t, c->xs, c->k[0], 0);
        }
    }
    if (status == RT_OK && c->stiff && !*event) status = rosenbrock(c, &t, t_stop, event);
    if (status != RT_OK) return status;
    if (!*event) *event = relation_flipped(c, c->ga);  /* c->ga: the indicators at t */
    memcpy(c->v + OFF_X, c->xs, sizeof(double) * MODEL.nx);
    c->time = t;
    c->dirty = 1;
    return RT_OK;
}

/* Co-Simulation step: inputs held over [t, t + H]; events (relations, sample()) are located inside
 * and handled by event iteration before integration goes on. */
int rt_do_step(Instance *c, double t, double H) {
    const double t_end = t + H;
    int status, event;
    if (fabs(t - c->time) > 1e-9 * (1.0 + fabs(t)))
        rt_log(c, RT_WARNING, "logStatusWarning", "doStep at t=%.17g but the FMU is at t=%.17g", t, c->time);
    if (H < 0) return fail(c, RT_ERROR, "doStep with negative step %g", H);
    c->time = t;
    c->t_u = t;  /* the inputs as set are their values at the communication point */
    if (c->stop_requested) return RT_OK;
    if (MODEL.ndelay && (status = record_here(c)) != RT_OK) return status;  /* the inputs as set, for delay() */
    if (rt_inputs_pending(c)) {  /* an Integer or Boolean input changed: an event at the step's start */
        c->dirty = 1;
        if ((status = record_here(c)) != RT_OK) return status;
        if ((status = event_iteration(c, 0)) != RT_OK) return status;
        if ((status = record_here(c)) != RT_OK) return status;
        if (c->stop_requested) return accepted_point(c);
    }
    while (c->time < t_end - eps_time(t_end)) {
        double tn = next_sample(c), t_stop = tn < t_end - eps_time(t_end) ? tn : t_end;
        if (c->time + c->delay_cap < t_stop) t_stop = c->time + c->delay_cap;  /* each piece recorded for delay() */
        if ((status = integrate(c, t_stop, &event)) != RT_OK) return status;
        if (!event && (status = record_here(c)) != RT_OK) return status;
        if (!event && isfinite(tn) && fabs(c->time - tn) <= eps_time(tn)) { c->time = tn; event = due_samples(c); }
        if (event) {
            c->dirty = 1;
            if ((status = record_here(c)) != RT_OK) return status;  /* the left limit, then the event's values */
            if ((status = event_iteration(c, 0)) != RT_OK) return status;
            if ((status = record_here(c)) != RT_OK) return status;
            if (c->stop_requested) return accepted_point(c);  /* the step ends at the event */
        }
    }
    c->time = t_end;
    c->dirty = 1;
    if (c->slopes) {  /* the inputs are now their extrapolated values at t_end, until set again */
        int i;
        for (i = 0; i < MODEL.nu; i++) c->v[OFF_U + i] += c->du[i] * (t_end - c->t_u);
        c->t_u = t_end;
    }
    return rt_completed_step(c);
}

/* ---- FMU state ----------------------------------------------------------------------- */

typedef struct { double time, h_next; int initialized, state, stop_requested; double data[]; } Snapshot;

/* The arrays an FMU state holds besides time and flags, in their order in the snapshot. */
#define SNAPSHOT_PARTS 7
static void snapshot_parts(Instance *c, double *part[SNAPSHOT_PARTS], size_t size[SNAPSHOT_PARTS]) {
    double *p[SNAPSHOT_PARTS] = {c->v, c->z, c->cpre, c->s_count, c->mprev, c->du, c->ipre};
    const int n[SNAPSHOT_PARTS] = {MODEL.nvars, MODEL.nz, MODEL.ncond, MODEL.nsample, MODEL.ng, MODEL.nu, MODEL.ndin};
    int k;
    for (k = 0; k < SNAPSHOT_PARTS; k++) { part[k] = p[k]; size[k] = (size_t)n[k]; }
}

static size_t snapshot_doubles(void) {
    return (size_t)MODEL.nvars + MODEL.nz + MODEL.ncond + MODEL.nsample + MODEL.ng + MODEL.nu + MODEL.ndin;
}

void *rt_get_fmu_state(Instance *c) {
    Snapshot *s;
    double *part[SNAPSHOT_PARTS];
    size_t size[SNAPSHOT_PARTS], at = 0;
    int k;
    if (MODEL.ndelay) { fail(c, RT_ERROR, "getFMUstate: the history of a delay() is not part of the FMU state"); return NULL; }
    s = malloc(sizeof *s + sizeof(double) * snapshot_doubles());
    if (!s) return NULL;
    s->time = c->time; s->h_next = c->h_next; s->initialized = c->initialized; s->state = c->state;
    s->stop_requested = c->stop_requested;
    snapshot_parts(c, part, size);
    for (k = 0; k < SNAPSHOT_PARTS; at += size[k++]) memcpy(s->data + at, part[k], sizeof(double) * size[k]);
    return s;
}

int rt_set_fmu_state(Instance *c, const void *state) {
    const Snapshot *s = state;
    double *part[SNAPSHOT_PARTS];
    size_t size[SNAPSHOT_PARTS], at = 0;
    int i, k;
    if (!s) return fail(c, RT_ERROR, "setFMUstate: null state");
    c->time = s->time; c->h_next = s->h_next; c->initialized = s->initialized; c->state = s->state;
    c->stop_requested = s->stop_requested;
    snapshot_parts(c, part, size);
    for (k = 0; k < SNAPSHOT_PARTS; at += size[k++]) memcpy(part[k], s->data + at, sizeof(double) * size[k]);
    for (i = 0, c->slopes = 0; i < MODEL.nu; i++) c->slopes = c->slopes || c->du[i] != 0;
    c->t_u = c->time;
    c->dirty = 1;
    return RT_OK;
}

void rt_free_fmu_state(void *s) { free(s); }

size_t rt_serialized_size(Instance *c) { (void)c; return sizeof(Snapshot) + sizeof(double) * snapshot_doubles(); }

int rt_serialize(Instance *c, const void *s, char *bytes, size_t size) {
    if (size < rt_serialized_size(c)) return fail(c, RT_ERROR, "serialize: buffer too small");
    memcpy(bytes, s, rt_serialized_size(c));
    return RT_OK;
}

void *rt_deserialize(Instance *c, const char *bytes, size_t size) {
    void *s;
    if (size != rt_serialized_size(c)) { fail(c, RT_ERROR, "deserialize: %zu bytes, expected %zu", size, rt_serialized_size(c)); return NULL; }
    s = malloc(size);
    if (s) memcpy(s, bytes, size);
    return s;
}

/* ---- build-time self-check entry point (not part of FMI) ------------------------------ */

static char check_message[1024];

static void check_logger(void *env, int status, const char *category, const char *message) {
    (void)env; (void)category;
    if (status >= RT_WARNING) snprintf(check_message, sizeof check_message, "%s", message);
}

/* Evaluate the model at one point exactly as the FMU does: p (in: independent values,
 * out: bound), x, u, d, t in; dx, w, dv out. Returns an RT_ status; message() says why. */
__attribute__((visibility("default"))) int fmus_evaluate(double t, double *p, const double *x, const double *u, const double *d,
                                                         double *dx, double *w, double *dv) {
    Instance *c = rt_instantiate("selfcheck", 1, check_logger, NULL, 0);
    int status, i;
    if (!c) return RT_FATAL;
    c->hold_delays = 1;  /* the delays' values are among the given d */
    check_message[0] = 0;
    memcpy(c->v + OFF_P, p, sizeof(double) * MODEL.np);
    memcpy(c->v + OFF_X, x, sizeof(double) * MODEL.nx);
    memcpy(c->v + OFF_U, u, sizeof(double) * MODEL.nu);
    memcpy(c->v + OFF_D, d, sizeof(double) * MODEL.nd);
    for (i = 0; i < MODEL.nx; i++) c->user_set[OFF_X + i] = 1;
    c->time = t;
    c->state = ST_INIT;
    /* bind parameters and take the loop guesses, but keep the given states */
    c->arg[0] = c->v + OFF_P;
    c->res[0] = p;
    gm_bind(c->arg, c->res, c->iw, c->w, 0);
    memcpy(c->v + OFF_P, p, sizeof(double) * MODEL.np);
    c->res[0] = c->xe;
    c->res[1] = c->z;
    gm_start(c->arg, c->res, c->iw, c->w, 0);
    status = evaluate(c, t, c->v + OFF_X, c->v + OFF_DX, 1);
    memcpy(dx, c->v + OFF_DX, sizeof(double) * MODEL.nx);
    memcpy(w, c->v + OFF_W, sizeof(double) * MODEL.nw);
    memcpy(dv, c->dv, sizeof(double) * MODEL.ndv);
    rt_free(c);
    return status;
}

__attribute__((visibility("default"))) const char *fmus_message(void) { return check_message; }
