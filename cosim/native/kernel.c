/* The master's inner loop for the slaves that need no Python within a step: Co-Simulation FMUs
 * (FMI 2 and 3), Model Exchange FMUs without events integrated by Dormand-Prince 5(4) (method
 * "DOPRI5"), noise sources and blocks with a compiled step (cosim.block.CStep), visited in the
 * Gauss-Seidel order over one value table V, one base step (kernel_step) or many (kernel_steps).
 *
 * Each entry gathers its inputs from V (gain * value + offset, as the Python path computes it:
 * built with -ffp-contract=off, so no fused multiply-add changes a bit), calls the FMU's own
 * functions through the pointers Python passes in, and writes its outputs back into V. Whatever
 * needs Python (an FMI status above Warning, a termination, an early return, a noise batch to
 * refill) makes kernel_step return the entry's index; Python deals with it and resumes. */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <time.h>

typedef int (*set2_fn)(void *, const uint32_t *, size_t, const double *);
typedef int (*get2_fn)(void *, const uint32_t *, size_t, double *);
typedef int (*set3_fn)(void *, const uint32_t *, size_t, const double *, size_t);
typedef int (*get3_fn)(void *, const uint32_t *, size_t, double *, size_t);
typedef int (*step2_fn)(void *, double, double, int);
typedef int (*step3_fn)(void *, double, double, bool, bool *, bool *, bool *, double *);
typedef int (*time_fn)(void *, double);
typedef int (*states_fn)(void *, const double *, size_t);
typedef int (*der_fn)(void *, double *, size_t);
typedef int (*block_fn)(double, double, const double *, double *, double *, const double *);

enum { K_FMU2 = 0, K_FMU3 = 1, K_NOISE = 2, K_ME2 = 3, K_ME3 = 4, K_BLOCK = 5 };
enum { AT_SET = 1, AT_STEP = 2, AT_GET = 3, AT_REFILL = 4 };
enum { HOLD = 0, INTERPOLATE = 1, EXTRAPOLATE = 2 };

/* keep in step with cosim/native/__init__.py (_Entry) */
typedef struct {
    int32_t kind;
    int32_t at;              /* out: where the entry stopped (AT_*) */
    int32_t status;          /* out: the FMI status there */
    int32_t n_in, n_out;
    int32_t pad;
    void *c;
    void *set, *get, *step;  /* block: step is its compiled step (block_fn) */
    const uint32_t *vr_in, *vr_out;  /* block: vr_in is each connected input's index in `in` */
    const int64_t *src;      /* V index of each input's source */
    const double *gain, *offset;
    double *in;              /* gathered inputs (block: all its inputs, in declaration order) */
    int64_t out;             /* V index of the first output */
    const double *z;         /* noise: rows x n_out unit samples */
    int64_t rows, row;
    const double *params;    /* noise: mean, sigma; block: its parameters */
    bool flags[4];           /* FMI 3 doStep: event, terminate, early return */
    double last;             /* FMI 3 lastSuccessfulTime */
    int64_t busy_ns, steps;
    /* Model Exchange (K_ME2, K_ME3) */
    void *set_time, *set_states, *get_der;
    int32_t nx, pad2;
    double *x;               /* the states, kept between steps (block: its state) */
    double *work;            /* 9 nx doubles: k1..k7, x_new, error (block: its n_out outputs) */
    const int32_t *mode;     /* per input: HOLD, INTERPOLATE, EXTRAPOLATE */
    double *prev;            /* per input: the value of the previous step */
    double *a, *b;           /* per input: u(t) = a + b (t - t0) over this step */
    double h_next, rtol, atol, dt_prev, max_step;
    int64_t rhs, rejected;
    /* CVode's callbacks (kernel_rhs, kernel_roots): the step's start and the indicator function */
    double t0;
    void *get_ind;
    int32_t nz, pad3;
} Entry;

static int64_t now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int set_inputs(Entry *x, double t, double t0) {
    for (int32_t i = 0; i < x->n_in; i++) x->in[i] = x->a[i] + x->b[i] * (t - t0);
    if (!x->n_in) return 0;
    if (x->kind == K_ME2) return ((set2_fn)x->set)(x->c, x->vr_in, (size_t)x->n_in, x->in);
    return ((set3_fn)x->set)(x->c, x->vr_in, (size_t)x->n_in, x->in, (size_t)x->n_in);
}

/* dx/dt at (t, y) with the inputs of time t */
static int rhs(Entry *x, double t, double t0, const double *y, double *dy) {
    int st;
    x->rhs++;
    if ((st = ((time_fn)x->set_time)(x->c, t)) > 1) return st;
    if ((st = ((states_fn)x->set_states)(x->c, y, (size_t)x->nx)) > 1) return st;
    if ((st = set_inputs(x, t, t0)) > 1) return st;
    return ((der_fn)x->get_der)(x->c, dy, (size_t)x->nx);
}

/* Dormand-Prince 5(4) from t0 to t1, the step size carried over from the last call
 * (Hairer, Norsett, Wanner, Solving ODEs I, table 5.2; error norm and step control as there). */
static int dopri5(Entry *x, double t0, double t1) {
    static const double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
    static const double a21 = 1.0 / 5, a31 = 3.0 / 40, a32 = 9.0 / 40, a41 = 44.0 / 45, a42 = -56.0 / 15,
                        a43 = 32.0 / 9, a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                        a54 = -212.0 / 729, a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247,
                        a64 = 49.0 / 176, a65 = -5103.0 / 18656, a71 = 35.0 / 384, a73 = 500.0 / 1113,
                        a74 = 125.0 / 192, a75 = -2187.0 / 6784, a76 = 11.0 / 84;
    static const double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                        e6 = 22.0 / 525, e7 = -1.0 / 40;
    int32_t n = x->nx, i;
    double *k1 = x->work, *k2 = k1 + n, *k3 = k2 + n, *k4 = k3 + n, *k5 = k4 + n, *k6 = k5 + n, *k7 = k6 + n;
    double *y1 = k7 + n, *yt = y1 + n, *y = x->x;
    double t = t0, h = x->h_next > 0 ? x->h_next : (t1 - t0);
    int st, last = 0;
    if ((st = rhs(x, t, t0, y, k1)) > 1) return st;
    while (!last) {
        if (h > x->max_step) h = x->max_step;
        if (t + h >= t1 - 1e-12 * (fabs(t1) + 1.0)) { h = t1 - t; last = 1; }
        for (i = 0; i < n; i++) yt[i] = y[i] + h * a21 * k1[i];
        if ((st = rhs(x, t + c2 * h, t0, yt, k2)) > 1) return st;
        for (i = 0; i < n; i++) yt[i] = y[i] + h * (a31 * k1[i] + a32 * k2[i]);
        if ((st = rhs(x, t + c3 * h, t0, yt, k3)) > 1) return st;
        for (i = 0; i < n; i++) yt[i] = y[i] + h * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
        if ((st = rhs(x, t + c4 * h, t0, yt, k4)) > 1) return st;
        for (i = 0; i < n; i++) yt[i] = y[i] + h * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
        if ((st = rhs(x, t + c5 * h, t0, yt, k5)) > 1) return st;
        for (i = 0; i < n; i++) yt[i] = y[i] + h * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
        if ((st = rhs(x, t + h, t0, yt, k6)) > 1) return st;
        for (i = 0; i < n; i++) y1[i] = y[i] + h * (a71 * k1[i] + a73 * k3[i] + a74 * k4[i] + a75 * k5[i] + a76 * k6[i]);
        if ((st = rhs(x, t + h, t0, y1, k7)) > 1) return st;
        double err = 0.0;
        for (i = 0; i < n; i++) {
            double e = h * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
            double sc = x->atol + x->rtol * fmax(fabs(y[i]), fabs(y1[i]));
            err += (e / sc) * (e / sc);
        }
        err = n ? sqrt(err / n) : 0.0;
        double factor = fmin(5.0, fmax(0.2, 0.9 * pow(fmax(err, 1e-10), -0.2)));
        if (err <= 1.0) {
            t = last ? t1 : t + h;
            for (i = 0; i < n; i++) { y[i] = y1[i]; k1[i] = k7[i]; }
            if (!last || h * factor > x->h_next) x->h_next = h * factor;
            h *= factor;
        } else {
            x->rejected++;
            last = 0;
            h *= fmin(1.0, factor);
            if (h < 1e-14 * (fabs(t) + 1.0)) return 3;
        }
    }
    return 0;
}

/* One communication step of a Model Exchange entry: input polynomials, integration, outputs at t1. */
static int me_step(Entry *x, double *V, double t, double h) {
    int32_t i;
    int st;
    for (i = 0; i < x->n_in; i++) {
        double u = V[x->src[i]] * x->gain[i] + x->offset[i], p = x->prev[i];
        if (x->mode[i] == INTERPOLATE) { x->a[i] = p; x->b[i] = (u - p) / h; }
        else if (x->mode[i] == EXTRAPOLATE && x->dt_prev > 0) { x->a[i] = u; x->b[i] = (u - p) / x->dt_prev; }
        else { x->a[i] = u; x->b[i] = 0.0; }
        x->prev[i] = u;
    }
    if ((st = dopri5(x, t, t + h)) > 1) return st;
    x->dt_prev = h;
    if ((st = ((time_fn)x->set_time)(x->c, t + h)) > 1) return st;
    if ((st = ((states_fn)x->set_states)(x->c, x->x, (size_t)x->nx)) > 1) return st;
    return set_inputs(x, t + h, t);
}

/* CVode's right-hand side and root function (CVRhsFn, CVRootFn) for an ME entry passed as
 * user data: the FMU at (t, y) with the inputs a + b (t - t0) of the current step. */
typedef struct { int64_t length; int32_t own_data; double *data; } NvContent;  /* N_Vector_Serial */
static double *nv_data(void *v) { return (*(NvContent **)v)->data; }

int kernel_rhs(double t, void *y, void *ydot, void *user) {
    Entry *x = user;
    return rhs(x, t, x->t0, nv_data(y), nv_data(ydot)) > 1 ? -1 : 0;
}

int kernel_roots(double t, void *y, double *g, void *user) {
    Entry *x = user;
    if (((time_fn)x->set_time)(x->c, t) > 1) return -1;
    if (x->nx && ((states_fn)x->set_states)(x->c, nv_data(y), (size_t)x->nx) > 1) return -1;
    if (set_inputs(x, t, x->t0) > 1) return -1;
    return ((der_fn)x->get_ind)(x->c, g, (size_t)x->nz) > 1 ? -1 : 0;
}

/* Step entries start..n-1 from t by h. Returns -1 when all are done, else the index of the
 * entry that needs Python (its `at` and `status` say why). One clock reading per entry: an
 * entry's time runs from the end of the previous one. */
int kernel_step(Entry *e, int32_t n, int32_t start, double *V, double t, double h) {
    int64_t t0 = now_ns();
    for (int32_t j = start; j < n; j++) {
        Entry *x = &e[j];
        int32_t i;
        int st;
        if (x->kind == K_ME2 || x->kind == K_ME3) {
            if ((st = me_step(x, V, t, h)) > 1) { x->at = AT_STEP; x->status = st; return j; }
            if (x->n_out) {
                st = x->kind == K_ME2 ? ((get2_fn)x->get)(x->c, x->vr_out, (size_t)x->n_out, V + x->out)
                                      : ((get3_fn)x->get)(x->c, x->vr_out, (size_t)x->n_out, V + x->out, (size_t)x->n_out);
                if (st > 1) goto get_failed;
            }
        } else if (x->kind == K_NOISE) {
            if (x->row >= x->rows) { x->at = AT_REFILL; return j; }
            const double *z = x->z + x->row * x->n_out;
            double mean = x->params[0], sigma = x->params[1];
            for (i = 0; i < x->n_out; i++) V[x->out + i] = mean + sigma * z[i];
            x->row++;
        } else if (x->kind == K_BLOCK) {
            for (i = 0; i < x->n_in; i++) x->in[x->vr_in[i]] = V[x->src[i]] * x->gain[i] + x->offset[i];
            if ((st = ((block_fn)x->step)(t, h, x->in, x->work, x->x, x->params)) != 0) {
                x->at = AT_STEP; x->status = st; return j;
            }
            for (i = 0; i < x->n_out; i++) V[x->out + i] = x->work[i];
        } else {
            for (i = 0; i < x->n_in; i++) x->in[i] = V[x->src[i]] * x->gain[i] + x->offset[i];
            if (x->kind == K_FMU2) {
                if (x->n_in && (st = ((set2_fn)x->set)(x->c, x->vr_in, (size_t)x->n_in, x->in)) > 1) goto set_failed;
                if ((st = ((step2_fn)x->step)(x->c, t, h, 1)) > 1) { x->at = AT_STEP; x->status = st; return j; }
                if (x->n_out && (st = ((get2_fn)x->get)(x->c, x->vr_out, (size_t)x->n_out, V + x->out)) > 1) goto get_failed;
            } else {
                if (x->n_in && (st = ((set3_fn)x->set)(x->c, x->vr_in, (size_t)x->n_in, x->in, (size_t)x->n_in)) > 1)
                    goto set_failed;
                st = ((step3_fn)x->step)(x->c, t, h, true, &x->flags[0], &x->flags[1], &x->flags[2], &x->last);
                if (st > 1 || x->flags[1] || x->flags[2]) { x->at = AT_STEP; x->status = st; return j; }
                if (x->n_out &&
                    (st = ((get3_fn)x->get)(x->c, x->vr_out, (size_t)x->n_out, V + x->out, (size_t)x->n_out)) > 1)
                    goto get_failed;
            }
        }
        int64_t t1 = now_ns();
        x->busy_ns += t1 - t0;
        x->steps++;
        t0 = t1;
        continue;
    set_failed:
        x->at = AT_SET; x->status = st; return j;
    get_failed:
        x->at = AT_GET; x->status = st; return j;
    }
    return -1;
}

/* Base steps k = 0..count-1 of entries 0..n-1, step k from (t0_ns + k h_ns) / 1e9 (the time
 * Python computes from the same integers). Returns count when all are done, else the k during
 * which entry *which needs Python (the entries before it have done step k). */
int64_t kernel_steps(Entry *e, int32_t n, double *V, int64_t t0_ns, int64_t h_ns, int64_t count, int32_t *which) {
    double h = (double)h_ns / 1e9;
    for (int64_t k = 0; k < count; k++) {
        int32_t j = kernel_step(e, n, 0, V, (double)(t0_ns + k * h_ns) / 1e9, h);
        if (j >= 0) { *which = j; return k; }
    }
    return count;
}
