/* The compiled twin of cosim.blocks.pid.PID.step (cosim.block.CStep): the same operations in the
 * same order, so both give the same bits (built with -ffp-contract=off).
 * u: measurement, setpoint, rate; y: u, error; s: integral, y_prev, has_y_prev;
 * p: kp, ki, kd, u_min, u_max, setpoint, use_setpoint_input, use_rate_input, sign, off. */
int pid_step(double t, double dt, const double *u, double *y, double *s, const double *p) {
    (void)t;
    double kp = p[0], ki = p[1], kd = p[2], lo = p[3], hi = p[4];
    double meas = u[0], r = p[6] != 0.0 ? u[1] : p[5], e = r - meas;
    y[1] = e;
    if (p[9] != 0.0) {
        s[0] = 0.0; s[1] = meas; s[2] = 1.0;
        y[0] = 0.0;
        return 0;
    }
    double dy = p[7] != 0.0 ? u[2] : (s[2] == 0.0 ? 0.0 : (meas - s[1]) / dt);
    s[1] = meas; s[2] = 1.0;
    double integral = s[0] + ki * e * dt;
    double v = kp * e + integral - kd * dy;
    if (v > hi) {
        v = hi;
        if (ki * e < 0) s[0] = integral;
    } else if (v < lo) {
        v = lo;
        if (ki * e > 0) s[0] = integral;
    } else {
        s[0] = integral;
    }
    y[0] = p[8] * v;
    return 0;
}
