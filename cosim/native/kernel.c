/* The master's inner loop for the slaves that need no Python within a step: Co-Simulation FMUs
 * (FMI 2 and 3), Model Exchange FMUs integrated by Dormand-Prince 5(4) (method "DOPRI5"), noise
 * sources and blocks with a compiled step (cosim.block.CStep), visited in the Gauss-Seidel order
 * over one value table V, one base step (kernel_step) or many (kernel_steps).
 *
 * Each entry gathers its inputs from V (gain * value + offset, as the Python path computes it:
 * built with -ffp-contract=off, so no fused multiply-add changes a bit), calls the FMU's own
 * functions through the pointers Python passes in, and writes its outputs back into V. Whatever
 * needs Python (an FMI status above Warning, a termination, an early return, a noise batch to
 * refill, a Model Exchange event) makes kernel_step return the entry's index; Python deals with
 * it and resumes. */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <time.h>

typedef int (*set2_fn)(void *, const uint32_t *, size_t, const double *);
typedef int (*get2_fn)(void *, const uint32_t *, size_t, double *);
typedef int (*set3_fn)(void *, const uint32_t *, size_t, const double *, size_t);
typedef int (*get3_fn)(void *, const uint32_t *, size_t, double *, size_t);
typedef int (*setder2_fn)(void *, const uint32_t *, size_t, const int32_t *, const double *);
typedef int (*step2_fn)(void *, double, double, int);
typedef int (*step3_fn)(void *, double, double, bool, bool *, bool *, bool *, double *);
typedef int (*time_fn)(void *, double);
typedef int (*states_fn)(void *, const double *, size_t);
typedef int (*der_fn)(void *, double *, size_t);
typedef int (*block_fn)(double, double, const double *, double *, double *, const double *);
typedef int (*completed2_fn)(void *, int, int *, int *);
typedef int (*completed3_fn)(void *, bool, bool *, bool *);

enum { K_FMU2 = 0, K_FMU3 = 1, K_NOISE = 2, K_ME2 = 3, K_ME3 = 4, K_BLOCK = 5 };
enum { AT_SET = 1, AT_STEP = 2, AT_GET = 3, AT_REFILL = 4, AT_EVENT = 5, AT_SET_DER = 6 };
/* why a Model Exchange entry stopped at an event (Entry.event, bits) */
enum { EV_STATE = 1, EV_TIME = 2, EV_STEP = 4, EV_TERMINATE = 8 };
#define ME_EVENT 100  /* dopri5's result at an event for Python: above every FMI status */
enum { HOLD = 0, INTERPOLATE = 1, EXTRAPOLATE = 2, SLOPE = 3, HERMITE = 4 };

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
    double *work;            /* 12 nx doubles: k1..k7, x_new, x_trial, dense output (block: its n_out outputs) */
    const int32_t *mode;     /* per input: HOLD, INTERPOLATE, EXTRAPOLATE, SLOPE, HERMITE (rates in der_in) */
    double *prev;            /* per input: the value of the previous step */
    double *a, *b;           /* per input: u(t) = a + s (b + s (c2 + s c3)), s = t - t0, over this step */
    double h_next, rtol, atol, dt_prev, max_step;
    int64_t rhs, rejected;
    /* CVode's callbacks (kernel_rhs, kernel_roots): the step's start and the indicator function */
    double t0;
    void *get_ind;
    int32_t nz, pad3;
    /* DOPRI5's events: the indicators at the last accepted point and a scratch row (2 nz), the
     * FMU's completedIntegratorStep (NULL when not called), the next time event (INFINITY: none),
     * where the integration stands within the step, the EV_* bits of an event handed to Python;
     * resume: the kernel goes on from t_cur (it stopped at an event); fresh: indicators and first
     * step size to be computed again at t_cur (set by Python at the start and after each event);
     * accepted: the steps accepted so far */
    double *ind;
    void *completed;
    double t_event, t_cur;
    int32_t event, resume, fresh, pad4;
    int64_t accepted;
    /* The input derivatives of derivative connections, gathered from V like the inputs. FMI 2
     * Co-Simulation: der_in[k] for vr_der[k], set with fmi2SetRealInputDerivatives (set_der) after
     * the values. Model Exchange: der_in holds a rate per input, vr_der[k] the input it goes to */
    int32_t n_der, pad5;
    void *set_der;
    const uint32_t *vr_der;
    const int32_t *der_order;
    const int64_t *der_src;
    const double *der_gain, *der_offset;
    double *der_in;
    double *c2, *c3;         /* Model Exchange, per input: the cubic's coefficients (HERMITE; else 0) */
    double *prev_rate;       /* Model Exchange, per input: the rate of the previous step (HERMITE) */
    const int32_t *rate_from;  /* Model Exchange, per input: the input whose value is its rate (der(u)), or -1 */
} Entry;

static int64_t now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int set_inputs(Entry *x, double t, double t0) {
    double s = t - t0;
    for (int32_t i = 0; i < x->n_in; i++) x->in[i] = x->a[i] + s * (x->b[i] + s * (x->c2[i] + s * x->c3[i]));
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

/* The FMU at (t, y) with the inputs of time t: where an event is handed to Python. */
static int set_point(Entry *x, double t, double t0, const double *y) {
    int st;
    if ((st = ((time_fn)x->set_time)(x->c, t)) > 1) return st;
    if (x->nx && (st = ((states_fn)x->set_states)(x->c, y, (size_t)x->nx)) > 1) return st;
    return set_inputs(x, t, t0);
}

/* Whether some indicator's relation z > 0 differs between za and zb (FMI 3, 3.1.6): touching
 * zero from above and leaving it upwards both count. */
static bool crossed(const double *za, const double *zb, int32_t nz) {
    for (int32_t i = 0; i < nz; i++)
        if ((za[i] > 0) != (zb[i] > 0)) return true;
    return false;
}

/* Initial step size from f(t, y) in k1 (Hairer, Norsett, Wanner, Solving ODEs I, II.4, as their
 * dopri5.f hinit); one right-hand side, into k2. */
static int first_step(Entry *x, double t, double t0, double h_max, double *h_out) {
    int32_t n = x->nx, i;
    double *k1 = x->work, *k2 = k1 + n, *yt = k1 + 8 * n, *y = x->x;
    double dnf = 0.0, dny = 0.0, der2 = 0.0, h, h1;
    int st;
    for (i = 0; i < n; i++) {
        double sk = x->atol + x->rtol * fabs(y[i]);
        dnf += (k1[i] / sk) * (k1[i] / sk);
        dny += (y[i] / sk) * (y[i] / sk);
    }
    h = fmin((dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 : 0.01 * sqrt(dny / dnf), h_max);
    for (i = 0; i < n; i++) yt[i] = y[i] + h * k1[i];
    if ((st = rhs(x, t + h, t0, yt, k2)) > 1) return st;
    for (i = 0; i < n; i++) {
        double d = (k2[i] - k1[i]) / (x->atol + x->rtol * fabs(y[i]));
        der2 += d * d;
    }
    der2 = fmax(sqrt(der2) / h, sqrt(dnf));
    h1 = der2 <= 1e-15 ? fmax(1e-6, h * 1e-3) : pow(0.01 / der2, 0.2);
    *h_out = fmin(fmin(100.0 * h, h1), h_max);
    return 0;
}

/* The earliest instant in (ta, ta + h] after which an indicator's relation differs from z, on the
 * step's dense output of order 4 (HNW I, II.6, contd5), by bisection on "some relation changed"
 * (as cosim.slaves.integrators.locate_event): it cannot fail, a change the dense output does not
 * reproduce converges to the step's end, several changes give the first. Returns the fraction
 * theta of the step; y(theta) in y1 (left as it is for theta = 1). */
static int locate(Entry *x, double ta, double h, double t0, double *theta) {
    static const double d1 = -12715105075.0 / 11282082432.0, d3 = 87487479700.0 / 32700410799.0,
                        d4 = -10690763975.0 / 1880347072.0, d5 = 701980252875.0 / 199316789632.0,
                        d6 = -1453857185.0 / 822651844.0, d7 = 69997945.0 / 29380423.0;
    int32_t n = x->nx, i;
    double *k1 = x->work, *k3 = k1 + 2 * n, *k4 = k1 + 3 * n, *k5 = k1 + 4 * n, *k6 = k1 + 5 * n, *k7 = k1 + 6 * n;
    double *y1 = k1 + 7 * n, *yt = k1 + 8 * n, *r3 = k1 + 9 * n, *r4 = k1 + 10 * n, *r5 = k1 + 11 * n, *y = x->x;
    double *za = x->ind, *zt = x->ind + x->nz, lo = 0.0, hi = 1.0, tol = 1e-12 * fmax(1.0, fabs(ta + h)) / h;
    int st;
    for (i = 0; i < n; i++) {
        double dy = y1[i] - y[i];
        r3[i] = h * k1[i] - dy;
        r4[i] = dy - h * k7[i] - r3[i];
        r5[i] = h * (d1 * k1[i] + d3 * k3[i] + d4 * k4[i] + d5 * k5[i] + d6 * k6[i] + d7 * k7[i]);
    }
    for (int it = 0; it < 200 && hi - lo > tol; it++) {
        double mid = 0.5 * (lo + hi), s = 1.0 - mid;
        if (mid <= lo || mid >= hi) break;
        for (i = 0; i < n; i++) yt[i] = y[i] + mid * (y1[i] - y[i] + s * (r3[i] + mid * (r4[i] + s * r5[i])));
        if ((st = set_point(x, ta + mid * h, t0, yt)) > 1) return st;
        if ((st = ((der_fn)x->get_ind)(x->c, zt, (size_t)x->nz)) > 1) return st;
        if (crossed(za, zt, x->nz)) hi = mid; else lo = mid;
    }
    if (hi < 1.0) {
        double s = 1.0 - hi;
        for (i = 0; i < n; i++) y1[i] = y[i] + hi * (y1[i] - y[i] + s * (r3[i] + hi * (r4[i] + s * r5[i])));
    }
    *theta = hi;
    return 0;
}

/* Dormand-Prince 5(4) from x->t_cur to t1 (the step's inputs from t0), the step size carried
 * over from the last call (HNW I, table 5.2; error norm and step control as there). After each
 * accepted step: the indicators, completedIntegratorStep, the time event; at an event the state
 * and the FMU are left there (x->t_cur, x->event) and ME_EVENT is returned. */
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
    double *y1 = k7 + n, *yt = y1 + n, *y = x->x, *z = x->ind, *zn = x->ind + x->nz;
    double t = x->t_cur, t_end = t1, eps = 1e-12 * (fabs(t1) + 1.0), h;
    int st, last = 0, timed = x->t_event <= t1 + eps;
    if (timed) t_end = fmin(fmax(x->t_event, t), t1);
    if ((st = rhs(x, t, t0, y, k1)) > 1) return st;
    if (x->fresh) {  /* the FMU is at (t, y) now */
        if (x->nz && (st = ((der_fn)x->get_ind)(x->c, z, (size_t)x->nz)) > 1) return st;
        x->h_next = 0.0;
        x->fresh = 0;
    }
    if (timed && t >= t_end - eps) {  /* due now (an event at the step's start or a zero interval) */
        x->t_cur = t_end;
        x->event = EV_TIME;
        return (st = set_point(x, t_end, t0, y)) > 1 ? st : ME_EVENT;
    }
    if (t >= t1 - eps) return 0;
    if (x->h_next > 0) h = x->h_next;
    else if (!n) h = t_end - t;
    else if ((st = first_step(x, t, t0, fmin(x->max_step, t_end - t), &h)) > 1) return st;
    while (!last) {
        if (h > x->max_step) h = x->max_step;
        if (t + h >= t_end - 1e-12 * (fabs(t_end) + 1.0)) { h = t_end - t; last = 1; }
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
            int ev = 0, moved = 0;  /* moved: the FMU was set elsewhere than the step's end */
            double t_new = last ? t_end : t + h;
            x->accepted++;
            if (x->nz) {  /* the FMU is at the step's end (FSAL stage) */
                if ((st = ((der_fn)x->get_ind)(x->c, zn, (size_t)x->nz)) > 1) return st;
                if (crossed(z, zn, x->nz)) {
                    double theta;
                    if ((st = locate(x, t, h, t0, &theta)) > 1) return st;
                    if (theta < 1.0) { t_new = t + theta * h; last = 0; }
                    ev = EV_STATE;
                    moved = 1;
                } else {
                    for (i = 0; i < x->nz; i++) z[i] = zn[i];
                }
            }
            t = t_new;
            for (i = 0; i < n; i++) { y[i] = y1[i]; k1[i] = k7[i]; }
            if (x->completed) {
                if (moved && (st = set_point(x, t, t0, y)) > 1) return st;
                moved = 0;
                if (x->kind == K_ME2) {
                    int enter = 0, term = 0;
                    st = ((completed2_fn)x->completed)(x->c, 1, &enter, &term);
                    ev |= (enter ? EV_STEP : 0) | (term ? EV_TERMINATE : 0);
                } else {
                    bool enter = false, term = false;
                    st = ((completed3_fn)x->completed)(x->c, true, &enter, &term);
                    ev |= (enter ? EV_STEP : 0) | (term ? EV_TERMINATE : 0);
                }
                if (st > 1) return st;
            }
            if (last && timed) ev |= EV_TIME;
            if (ev) {
                x->t_cur = t;
                x->event = ev;
                /* also at the step's end: the FSAL stage ran at t + h, which may differ from t_end in the last bit */
                return (st = set_point(x, t, t0, y)) > 1 ? st : ME_EVENT;
            }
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

/* One communication step of a Model Exchange entry: input polynomials, integration, outputs at t1;
 * after an event (x->resume) the integration goes on from x->t_cur with the same polynomials. */
static int me_step(Entry *x, double *V, double t, double h) {
    int32_t i;
    int st;
    if (!x->resume) {
        for (i = 0; i < x->n_der; i++) x->der_in[x->vr_der[i]] = V[x->der_src[i]] * x->der_gain[i] + x->der_offset[i];
        for (i = 0; i < x->n_in; i++) {
            int32_t j = x->rate_from[i];
            if (j >= 0) x->der_in[i] = V[x->src[j]] * x->gain[j] + x->offset[j];
        }
        for (i = 0; i < x->n_in; i++) {
            double u = V[x->src[i]] * x->gain[i] + x->offset[i], p = x->prev[i];
            x->c2[i] = x->c3[i] = 0.0;
            if (x->mode[i] == SLOPE) { x->a[i] = u; x->b[i] = x->der_in[i]; }
            else if (x->mode[i] == HERMITE) {  /* the cubic through p, u with the rates m0, m1 */
                double m0 = x->prev_rate[i], m1 = x->der_in[i], du = (u - p) / h;
                x->a[i] = p; x->b[i] = m0;
                x->c2[i] = (3.0 * du - 2.0 * m0 - m1) / h;
                x->c3[i] = (m0 + m1 - 2.0 * du) / (h * h);
                x->prev_rate[i] = m1;
            }
            else if (x->mode[i] == INTERPOLATE) { x->a[i] = p; x->b[i] = (u - p) / h; }
            else if (x->mode[i] == EXTRAPOLATE && x->dt_prev > 0) { x->a[i] = u; x->b[i] = (u - p) / x->dt_prev; }
            else { x->a[i] = u; x->b[i] = 0.0; }
            x->prev[i] = u;
        }
        /* der(u) of a Hermite u (with no rate of its own) is the cubic's derivative: the two agree */
        for (i = 0; i < x->n_in; i++) {
            int32_t j = x->rate_from[i];
            if (j < 0 || x->mode[i] != HERMITE || x->mode[j] == SLOPE || x->mode[j] == HERMITE) continue;
            x->a[j] = x->b[i]; x->b[j] = 2.0 * x->c2[i]; x->c2[j] = 3.0 * x->c3[i]; x->c3[j] = 0.0;
        }
        x->t_cur = t;
    }
    x->resume = 0;
    if ((st = dopri5(x, t, t + h)) > 1) {
        x->resume = st == ME_EVENT;
        return st;
    }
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
            if ((st = me_step(x, V, t, h)) > 1) {
                x->at = st == ME_EVENT ? AT_EVENT : AT_STEP;
                x->status = st;
                x->busy_ns += now_ns() - t0;  /* the time up to the event: Python's share is added to it */
                return j;
            }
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
                if (x->n_der) {
                    for (i = 0; i < x->n_der; i++) x->der_in[i] = V[x->der_src[i]] * x->der_gain[i] + x->der_offset[i];
                    st = ((setder2_fn)x->set_der)(x->c, x->vr_der, (size_t)x->n_der, x->der_order, x->der_in);
                    if (st > 1) { x->at = AT_SET_DER; x->status = st; return j; }
                }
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
