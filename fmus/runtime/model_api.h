/* The generated functions the runtime calls, with CasADi's signatures (model_gen.c defines them).
 *
 * Declared here rather than through the generated model_gen.h, whose contents differ from model to
 * model only in macros the runtime does not use: runtime.c then compiles once for every model
 * (fmus/package.py caches its object file).
 */
#ifndef FMUS_MODEL_API_H
#define FMUS_MODEL_API_H

#ifndef casadi_real
#define casadi_real double
#endif

#ifndef casadi_int
#define casadi_int long long int
#endif

#define FMUS_GENERATED(f) \
    int f(const casadi_real **arg, casadi_real **res, casadi_int *iw, casadi_real *w, int mem); \
    int f##_work(casadi_int *sz_arg, casadi_int *sz_res, casadi_int *sz_iw, casadi_int *sz_w);

FMUS_GENERATED(gm_resid)
FMUS_GENERATED(gm_eval)
FMUS_GENERATED(gm_deriv)
FMUS_GENERATED(gm_init)
FMUS_GENERATED(gm_bind)
FMUS_GENERATED(gm_start)
FMUS_GENERATED(gm_jac)
FMUS_GENERATED(gm_assert)
FMUS_GENERATED(gm_event)
FMUS_GENERATED(gm_ind)
FMUS_GENERATED(gm_sample)
FMUS_GENERATED(gm_dstart)
FMUS_GENERATED(gm_delay)
FMUS_GENERATED(gm_delaytime)

#undef FMUS_GENERATED

#endif
