/* The master's inner loop for the slaves that need no Python within a step: Co-Simulation FMUs
 * (FMI 2 and 3) and noise sources, visited in the Gauss-Seidel order over one value table V.
 *
 * Each entry gathers its inputs from V (gain * value + offset, as the Python path computes it:
 * built with -ffp-contract=off, so no fused multiply-add changes a bit), calls the FMU's own
 * functions through the pointers Python passes in, and writes its outputs back into V. Whatever
 * needs Python (an FMI status above Warning, a termination, an early return, a noise batch to
 * refill) makes kernel_step return the entry's index; Python deals with it and resumes. */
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

enum { K_FMU2 = 0, K_FMU3 = 1, K_NOISE = 2 };
enum { AT_SET = 1, AT_STEP = 2, AT_GET = 3, AT_REFILL = 4 };

/* keep in step with cosim/native/__init__.py (_Entry) */
typedef struct {
    int32_t kind;
    int32_t at;              /* out: where the entry stopped (AT_*) */
    int32_t status;          /* out: the FMI status there */
    int32_t n_in, n_out;
    int32_t pad;
    void *c;
    void *set, *get, *step;
    const uint32_t *vr_in, *vr_out;
    const int64_t *src;      /* V index of each input's source */
    const double *gain, *offset;
    double *in;              /* gathered inputs */
    int64_t out;             /* V index of the first output */
    const double *z;         /* noise: rows x n_out unit samples */
    int64_t rows, row;
    const double *params;    /* noise: mean, sigma */
    bool flags[4];           /* FMI 3 doStep: event, terminate, early return */
    double last;             /* FMI 3 lastSuccessfulTime */
    int64_t busy_ns, steps;
} Entry;

static int64_t now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

/* Step entries start..n-1 from t by h. Returns -1 when all are done, else the index of the
 * entry that needs Python (its `at` and `status` say why). */
int kernel_step(Entry *e, int32_t n, int32_t start, double *V, double t, double h) {
    for (int32_t j = start; j < n; j++) {
        Entry *x = &e[j];
        int64_t t0 = now_ns();
        int32_t i;
        int st;
        if (x->kind == K_NOISE) {
            if (x->row >= x->rows) { x->at = AT_REFILL; return j; }
            const double *z = x->z + x->row * x->n_out;
            double mean = x->params[0], sigma = x->params[1];
            for (i = 0; i < x->n_out; i++) V[x->out + i] = mean + sigma * z[i];
            x->row++;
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
        x->busy_ns += now_ns() - t0;
        x->steps++;
        continue;
    set_failed:
        x->at = AT_SET; x->status = st; return j;
    get_failed:
        x->at = AT_GET; x->status = st; return j;
    }
    return -1;
}
