/* The compiled twin of experiments.blocks.AveragingADC.step (cosim.block.CStep): the same
 * operations in the same order, so both give the same bits (built with -ffp-contract=off).
 * u: u; y: y; s: t0, samples, sum, count; p: period, time slack. */
#include <math.h>

int averaging_adc_step(double t, double dt, const double *u, double *y, double *s, const double *p) {
    s[2] += u[0];
    s[3] += 1.0;
    double due = floor((t + dt - s[0]) / p[0] + p[1]) - s[1];
    if (due > 0) {
        y[0] = s[2] / s[3];
        s[2] = 0.0; s[3] = 0.0;
        s[1] += due;
    }
    return 0;
}
