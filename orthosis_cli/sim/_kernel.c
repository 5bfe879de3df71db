/*
 * The compiled copy of the closed loop of Fig. 8 (see kernel.py for why it exists and how it is pinned).
 *
 * Every function works on flat double arrays laid out by the offsets below; kernel.py reads the layout
 * from okr_layout(), so the offsets live here only.  No global state: every call is reentrant, and the
 * Python side calls these through ctypes, which releases the GIL, so cells run on threads.
 *
 * Floating point: IEEE double, no fast-math, no contraction into fused multiply-adds (-ffp-contract=off
 * in setup.py), so a result does not depend on the CPU's instruction set.
 */
#include <Python.h>
#include <math.h>
#include <stdint.h>

/* -- the plant vector -------------------------------------------------------------------------------- */
#define P_PHI 0 /* 6: Phi_1..Phi_6 */
#define P_L1 6
#define P_L2 7
#define P_G 8
#define P_ANKLE 9 /* 7: k_p, k_d, theta_p, theta_d, theta_0, beta, theta_star */
#define P_FR 16   /* 8: d_ap, d_ad, d_k, d_h, c_k, c_h, b_k, b_h */
#define P_QR 24
#define P_QR_W 25
#define P_SGN_W 26
#define P_FLAGS 27 /* 5: ankle_stiffness, ankle_damping, viscous, coulomb, bias */
#define P_LIMIT 32 /* actuator torque limit (inf when none) */
#define P_MASS 33
#define P_H 34
#define P_HEEL 35
#define P_TOE 36
#define N_PLANT 37

/* -- the controller vector ---------------------------------------------------------------------------- */
#define CTRL_PASSIVE 0
#define CTRL_MBC 1
#define CTRL_LINEAR 2
#define C_CODE 0
#define C_GAINS 1 /* 12: mbc gains (8) or P (6) and D (6), row-major, rows knee and hip */
#define C_PHI 13  /* 6: the controller's model: Phi_1..Phi_6 (the MBC's momentum and gravity terms) */
#define C_L1 19
#define C_L2 20
#define C_G 21
#define N_CTRL 22

/* -- the engine's settings ---------------------------------------------------------------------------- */
#define S_DT 0
#define S_STEPS 1
#define S_BAND 2
#define S_DESTAB 3
#define S_HYPER 4
#define S_EARLY 5
#define S_REST_SPEED 6
#define S_REST_MARGIN 7
#define S_REST_TORQUE 8
#define S_STOP_AT_FAILURE 9
#define N_SETTINGS 10

/* -- the result row of okr_run_cells ------------------------------------------------------------------ */
#define N_FIELDS 11

/* the layout, for kernel.py: keep the order of LAYOUT_NAMES there */
static const int64_t LAYOUT[] = {
    P_PHI, P_L1, P_L2, P_G, P_ANKLE, P_FR, P_QR, P_QR_W, P_SGN_W, P_FLAGS, P_LIMIT, P_MASS, P_H, P_HEEL, P_TOE,
    N_PLANT, CTRL_PASSIVE, CTRL_MBC, CTRL_LINEAR, C_CODE, C_GAINS, C_PHI, C_L1, C_L2, C_G, N_CTRL, S_DT, S_STEPS,
    S_BAND, S_DESTAB, S_HYPER, S_EARLY, S_REST_SPEED, S_REST_MARGIN, S_REST_TORQUE, S_STOP_AT_FAILURE, N_SETTINGS,
    N_FIELDS,
};

int64_t okr_layout(int64_t *out, int64_t n) {
    int64_t m = (int64_t)(sizeof(LAYOUT) / sizeof(LAYOUT[0]));
    for (int64_t i = 0; i < n && i < m; i++) out[i] = LAYOUT[i];
    return m;
}

static const double HALF_PI = 1.57079632679489661923;

/* tanh with one exp (measured 17% faster per cell than tanh; |error| ~1e-16); exactly +-1 where tanh
 * rounds to +-1 (|z| > 19.1) */
static inline double tanh1(double z) {
    if (z > 20.0) return 1.0;
    if (z < -20.0) return -1.0;
    double e = exp(-2.0 * fabs(z));
    double r = (1.0 - e) / (1.0 + e);
    return z >= 0.0 ? r : -r;
}

typedef struct {
    double c1, s1, c2, s2, c3, s3, c12, s12, c123, s123, c23, s23;
} Trig;

/* six transcendental calls; the sums of angles by the addition theorems (rounding ~1e-16) */
static inline Trig trig(const double *x) {
    Trig t;
    t.c1 = cos(x[0]);
    t.s1 = sin(x[0]);
    t.c2 = cos(x[1]);
    t.s2 = sin(x[1]);
    t.c3 = cos(x[2]);
    t.s3 = sin(x[2]);
    t.c12 = t.c1 * t.c2 - t.s1 * t.s2;
    t.s12 = t.s1 * t.c2 + t.c1 * t.s2;
    t.c123 = t.c12 * t.c3 - t.s12 * t.s3;
    t.s123 = t.s12 * t.c3 + t.c12 * t.s3;
    t.c23 = t.c2 * t.c3 - t.s2 * t.s3;
    t.s23 = t.s2 * t.c3 + t.c2 * t.s3;
    return t;
}

/* [u2, u3] before saturation (controllers.py: MomentumController, LinearController, PassiveController) */
static inline void control(const double *x, const Trig *t, const double *c, double *u2, double *u3) {
    const double *k = c + C_GAINS;
    double q1 = x[0], q2 = x[1], q3 = x[2], d1 = x[3], d2 = x[4], d3 = x[5];
    int code = (int)c[C_CODE];
    if (code == CTRL_MBC) {
        double p1 = c[C_PHI], p2 = c[C_PHI + 1], p3 = c[C_PHI + 2];
        double p4 = c[C_PHI + 3], p5 = c[C_PHI + 4], p6 = c[C_PHI + 5];
        double l1 = c[C_L1], l2 = c[C_L2], g = c[C_G];
        double w1 = d1, w2 = d1 + d2, w3 = w2 + d3;
        /* momentum (pendulum.link_rows / momentum), Eq. 13-14 */
        double r1 = p2 + l1 * p3 * t->c2 + l1 * p5 * t->c23;
        double r2 = p4 + l1 * p3 * t->c2 + l2 * p5 * t->c3;
        double r3 = p6 + l1 * p5 * t->c23 + l2 * p5 * t->c3;
        double L = r1 * w1 + r2 * w2 + r3 * w3;
        double Lp = -g * (p1 * t->c1 + p3 * t->c12 + p5 * t->c123);
        double Lpp = g * (w1 * t->s1 * p1 + w2 * t->s12 * p3 + w3 * t->s123 * p5);
        /* gravity compensation G2, G3 (pendulum.gravity) */
        double g2 = g * p3 * t->c12;
        double g3 = g * p5 * t->c123;
        double a2 = k[0] * L + k[1] * Lp + k[2] * Lpp;
        double a3 = k[3] * L + k[4] * Lp + k[5] * Lpp;
        *u2 = a2 + k[6] * (q1 - HALF_PI) + (g2 + g3);
        *u3 = a3 + k[7] * q2 + g3;
    } else if (code == CTRL_LINEAR) {
        double e1 = q1 - HALF_PI;
        *u2 = -(e1 * k[0] + q2 * k[1] + q3 * k[2]) - (d1 * k[6] + d2 * k[7] + d3 * k[8]);
        *u3 = -(e1 * k[3] + q2 * k[4] + q3 * k[5]) - (d1 * k[9] + d2 * k[10] + d3 * k[11]);
    } else {
        *u2 = 0.0;
        *u3 = 0.0;
    }
}

typedef struct {
    double a1, a2, a3; /* qdd */
    double u1, u2, u3; /* the foot's torque and the saturated actuator torques */
} Accel;

/* qdd of the plant (Plant.accel) for actuator torques [u2, u3] */
static inline Accel accel(const double *x, const Trig *t, const double *p, double u2, double u3) {
    Accel r;
    double p1 = p[P_PHI], p2 = p[P_PHI + 1], p3 = p[P_PHI + 2];
    double p4 = p[P_PHI + 3], p5 = p[P_PHI + 4], p6 = p[P_PHI + 5];
    double l1 = p[P_L1], l2 = p[P_L2], g = p[P_G];
    double q1 = x[0], d1 = x[3], d2 = x[4], d3 = x[5];
    double w1 = d1, w2 = d1 + d2, w3 = w2 + d3;
    double lim = p[P_LIMIT];
    u2 = fmin(fmax(u2, -lim), lim);
    u3 = fmin(fmax(u3, -lim), lim);
    /* gravity (pendulum.gravity) */
    double g1 = g * p1 * t->c1, g2 = g * p3 * t->c12, g3 = g * p5 * t->c123;
    double G1 = g1 + g2 + g3, G2 = g2 + g3, G3 = g3;
    /* foot (ankle.Ankle.torque) */
    double u1 = 0.0;
    if (p[P_FLAGS] != 0.0) {
        double kp = p[P_ANKLE], kd = p[P_ANKLE + 1], thp = p[P_ANKLE + 2], thd = p[P_ANKLE + 3];
        double th0 = p[P_ANKLE + 4], beta = p[P_ANKLE + 5], thstar = p[P_ANKLE + 6];
        double th = q1 - HALF_PI + thstar;
        double S = 0.5 * (1.0 + tanh1(0.5 * ((th - th0) / beta)));
        u1 = -((1.0 - S) * kp * (th - thp) + S * kd * (th - thd));
    }
    /* non-nominal terms (friction.torque) */
    double f1 = 0.0, f2 = 0.0, f3 = 0.0;
    if (p[P_FLAGS + 1] != 0.0) {
        double xs = q1 - (HALF_PI + p[P_QR]);
        double s = 0.5 * (1.0 + tanh1(0.5 * (xs / p[P_QR_W])));
        f1 = f1 + ((1.0 - s) * p[P_FR] + s * p[P_FR + 1]) * d1;
    }
    if (p[P_FLAGS + 2] != 0.0) {
        f2 = f2 + p[P_FR + 2] * d2;
        f3 = f3 + p[P_FR + 3] * d3;
    }
    if (p[P_FLAGS + 3] != 0.0) {
        f2 = f2 + p[P_FR + 4] * tanh1(0.5 * d2 / p[P_SGN_W]);
        f3 = f3 + p[P_FR + 5] * tanh1(0.5 * d3 / p[P_SGN_W]);
    }
    if (p[P_FLAGS + 4] != 0.0) {
        f2 = f2 + p[P_FR + 6];
        f3 = f3 + p[P_FR + 7];
    }
    /* Coriolis (pendulum.coriolis) */
    double a_ = l1 * p3, b_ = l1 * p5, c_ = l2 * p5;
    double h1 = -a_ * t->s2 * w2 * w2 - b_ * t->s23 * w3 * w3;
    double h2 = a_ * t->s2 * w1 * w1 - c_ * t->s3 * w3 * w3;
    double h3 = b_ * t->s23 * w1 * w1 + c_ * t->s3 * w2 * w2;
    double H1 = h1 + h2 + h3, H2 = h2 + h3, H3 = h3;
    /* mass matrix (pendulum.mass_matrix) */
    double m12 = a_ * t->c2, m13 = b_ * t->c23, m23 = c_ * t->c3;
    double M33 = p6, M23 = m23 + p6, M13 = m13 + m23 + p6;
    double M22 = p4 + 2.0 * m23 + p6;
    double M12 = m12 + m13 + p4 + 2.0 * m23 + p6;
    double M11 = p2 + p4 + p6 + 2.0 * (m12 + m13 + m23);
    double b0 = u1 - f1 - H1 - G1, b1 = u2 - f2 - H2 - G2, b2 = u3 - f3 - H3 - G3;
    /* closed-form symmetric solve (pendulum.solve3) */
    double A = M22 * M33 - M23 * M23, B = M13 * M23 - M12 * M33, C = M12 * M23 - M13 * M22;
    double D = M11 * M33 - M13 * M13, E = M12 * M13 - M11 * M23, F = M11 * M22 - M12 * M12;
    double det = M11 * A + M12 * B + M13 * C;
    r.a1 = (A * b0 + B * b1 + C * b2) / det;
    r.a2 = (B * b0 + D * b1 + E * b2) / det;
    r.a3 = (C * b0 + E * b1 + F * b2) / det;
    r.u1 = u1;
    r.u2 = u2;
    r.u3 = u3;
    return r;
}

/* ZMP (Model.zmp, m, anterior-positive) and L (Eq. 13) of the plant at state x with accelerations a */
static inline void zmp_momentum(const double *x, const Trig *t, const double *p, const Accel *a, double *zmp,
                                double *Lout) {
    double p1 = p[P_PHI], p2 = p[P_PHI + 1], p3 = p[P_PHI + 2];
    double p4 = p[P_PHI + 3], p5 = p[P_PHI + 4], p6 = p[P_PHI + 5];
    double l1 = p[P_L1], l2 = p[P_L2], g = p[P_G];
    double d1 = x[3], d2 = x[4], d3 = x[5];
    double w1 = d1, w2 = d1 + d2, w3 = w2 + d3;
    double r1 = p2 + l1 * p3 * t->c2 + l1 * p5 * t->c23;
    double r2 = p4 + l1 * p3 * t->c2 + l2 * p5 * t->c3;
    double r3 = p6 + l1 * p5 * t->c23 + l2 * p5 * t->c3;
    double L = r1 * w1 + r2 * w2 + r3 * w3;
    /* tau = dL/dt - L', dP = d^2/dt^2 sum m_k C_k */
    double wd1 = a->a1, wd2 = a->a1 + a->a2, wd3 = wd2 + a->a3;
    double dc2 = -t->s2 * d2, dc3 = -t->s3 * d3, dc23 = -t->s23 * (d2 + d3);
    double dr1 = l1 * p3 * dc2 + l1 * p5 * dc23;
    double dr2 = l1 * p3 * dc2 + l2 * p5 * dc3;
    double dr3 = l1 * p5 * dc23 + l2 * p5 * dc3;
    double Ldot = r1 * wd1 + r2 * wd2 + r3 * wd3 + dr1 * w1 + dr2 * w2 + dr3 * w3;
    double Lp0 = -g * (p1 * t->c1 + p3 * t->c12 + p5 * t->c123);
    double tau = Ldot - Lp0;
    double ax = p1 * (-t->s1 * wd1 - t->c1 * w1 * w1) + p3 * (-t->s12 * wd2 - t->c12 * w2 * w2) +
                p5 * (-t->s123 * wd3 - t->c123 * w3 * w3);
    double ay = p1 * (t->c1 * wd1 - t->s1 * w1 * w1) + p3 * (t->c12 * wd2 - t->s12 * w2 * w2) +
                p5 * (t->c123 * wd3 - t->s123 * w3 * w3);
    *zmp = -(tau - p[P_H] * ax) / (ay + p[P_MASS] * g);
    *Lout = L;
}

/* k = f(x) of the closed loop, without the outputs (the RK4 stages that are not samples) */
static inline void deriv(const double *x, const double *p, const double *c, double *k) {
    Trig t = trig(x);
    double u2, u3;
    control(x, &t, c, &u2, &u3);
    Accel a = accel(x, &t, p, u2, u3);
    k[0] = x[3];
    k[1] = x[4];
    k[2] = x[5];
    k[3] = a.a1;
    k[4] = a.a2;
    k[5] = a.a3;
}

static inline void held_deriv(const double *x, const double *p, double u2, double u3, double *k) {
    Trig t = trig(x);
    Accel a = accel(x, &t, p, u2, u3);
    k[0] = x[3];
    k[1] = x[4];
    k[2] = x[5];
    k[3] = a.a1;
    k[4] = a.a2;
    k[5] = a.a3;
}

static inline void outputs(const double *x, const Trig *t, const double *p, const Accel *a, double *out) {
    double z, L;
    zmp_momentum(x, t, p, a, &z, &L);
    out[0] = a->a1;
    out[1] = a->a2;
    out[2] = a->a3;
    out[3] = a->u2;
    out[4] = a->u3;
    out[5] = a->u1;
    out[6] = z;
    out[7] = L;
}

/* out (n, 8) = qdd (3), saturated u2, u3, u1, ZMP, L at each row of X (n, 6) */
void okr_eval_batch(int64_t n, const double *X, const double *p, const double *c, double *out) {
    for (int64_t i = 0; i < n; i++) {
        const double *x = X + 6 * i;
        Trig t = trig(x);
        double u2, u3;
        control(x, &t, c, &u2, &u3);
        Accel a = accel(x, &t, p, u2, u3);
        outputs(x, &t, p, &a, out + 8 * i);
    }
}

void okr_rhs(const double *x, const double *p, const double *c, double *xdot) { deriv(x, p, c, xdot); }

/* as okr_eval_batch, each row with its own plant P[i] and actuator torques U[i] */
void okr_eval_held(int64_t n, const double *X, const double *P, const double *U, double *out) {
    for (int64_t i = 0; i < n; i++) {
        const double *x = X + 6 * i;
        Trig t = trig(x);
        Accel a = accel(x, &t, P + N_PLANT * i, U[2 * i], U[2 * i + 1]);
        outputs(x, &t, P + N_PLANT * i, &a, out + 8 * i);
    }
}

/* one classical RK4 step of length h for each row, torques U (n, 2) held over the step */
void okr_step_held(int64_t n, const double *X, const double *P, const double *U, double h, double *Xn) {
    double xs[6], k1[6], k2[6], k3[6], k4[6];
    for (int64_t i = 0; i < n; i++) {
        const double *x = X + 6 * i;
        const double *p = P + N_PLANT * i;
        double u2 = U[2 * i], u3 = U[2 * i + 1];
        held_deriv(x, p, u2, u3, k1);
        for (int j = 0; j < 6; j++) xs[j] = x[j] + 0.5 * h * k1[j];
        held_deriv(xs, p, u2, u3, k2);
        for (int j = 0; j < 6; j++) xs[j] = x[j] + 0.5 * h * k2[j];
        held_deriv(xs, p, u2, u3, k3);
        for (int j = 0; j < 6; j++) xs[j] = x[j] + h * k3[j];
        held_deriv(xs, p, u2, u3, k4);
        for (int j = 0; j < 6; j++) Xn[6 * i + j] = x[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    }
}

/* states of one run, RK4 at dt, every `every`-th step: out (n_steps / every + 1, 6) */
void okr_run_trajectory(const double *x0, const double *p, const double *c, double dt, int64_t n_steps, int64_t every,
                        double *out) {
    double x[6], xs[6], k1[6], k2[6], k3[6], k4[6];
    double h2 = 0.5 * dt;
    for (int j = 0; j < 6; j++) x[j] = out[j] = x0[j];
    for (int64_t step = 1; step <= n_steps; step++) {
        deriv(x, p, c, k1);
        for (int j = 0; j < 6; j++) xs[j] = x[j] + h2 * k1[j];
        deriv(xs, p, c, k2);
        for (int j = 0; j < 6; j++) xs[j] = x[j] + h2 * k2[j];
        deriv(xs, p, c, k3);
        for (int j = 0; j < 6; j++) xs[j] = x[j] + dt * k3[j];
        deriv(xs, p, c, k4);
        for (int j = 0; j < 6; j++) x[j] = x[j] + (dt / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        if (step % every == 0)
            for (int j = 0; j < 6; j++) out[6 * (step / every) + j] = x[j];
    }
}

/* The viability engine: see run_cells in kernel.py. */
void okr_run_cells(int64_t n, const double *X0, const double *P, const double *C, const int64_t *pi, const int64_t *ci,
                   const double *s, double *res) {
    double dt = s[S_DT];
    int64_t n_steps = (int64_t)s[S_STEPS];
    double band = s[S_BAND], destab = s[S_DESTAB], hyper = s[S_HYPER];
    int early_stop = s[S_EARLY] != 0.0, stop_at_failure = s[S_STOP_AT_FAILURE] != 0.0;
    double rest_speed = s[S_REST_SPEED], rest_margin = s[S_REST_MARGIN], rest_torque = s[S_REST_TORQUE];
    double h2 = 0.5 * dt;
    double x[6], xs[6], k1[6], k2[6], k3[6], k4[6];
    for (int64_t cell = 0; cell < n; cell++) {
        const double *p = P + N_PLANT * pi[cell];
        const double *c = C + N_CTRL * ci[cell];
        double heel = p[P_HEEL], toe = p[P_TOE];
        for (int j = 0; j < 6; j++) x[j] = X0[6 * cell + j];
        double pk2 = 0.0, pk3 = 0.0, maxq2 = -INFINITY, maxdev = 0.0, zmin = INFINITY, zmax = -INFINITY;
        int64_t nout = 0, last_out = -1, first_fail = -1, ns = 0, stopped = n_steps;
        for (int64_t step = 0; step <= n_steps; step++) {
            /* the sample at t = step * dt; its evaluation is also RK4's first stage */
            Trig t = trig(x);
            double u2, u3, z, L;
            control(x, &t, c, &u2, &u3);
            Accel a = accel(x, &t, p, u2, u3);
            zmp_momentum(x, &t, p, &a, &z, &L);
            double au2 = fabs(a.u2), au3 = fabs(a.u3);
            if (au2 > pk2) pk2 = au2;
            if (au3 > pk3) pk3 = au3;
            if (x[1] > maxq2) maxq2 = x[1];
            double dev = fmax(fmax(fabs(x[0] - HALF_PI), fabs(x[1])), fabs(x[2]));
            if (dev > maxdev) maxdev = dev;
            if (z < zmin) zmin = z;
            if (z > zmax) zmax = z;
            int inside = z >= heel && z <= toe;
            if (!inside) nout++;
            if (dev > band) last_out = step;
            ns++;
            int failed = x[1] >= hyper || !inside || dev > destab;
            if (failed && first_fail < 0) first_fail = step;
            if (step == n_steps) break;
            if (stop_at_failure && failed) {
                stopped = step;
                break;
            }
            if (early_stop) {
                if (dev > destab) {
                    stopped = step;
                    break;
                }
                if (dev < band - rest_margin && fmax(fmax(fabs(x[3]), fabs(x[4])), fabs(x[5])) < rest_speed &&
                    x[1] < hyper - rest_margin && au2 < pk2 - rest_torque && au3 < pk3 - rest_torque && inside) {
                    stopped = step;
                    break;
                }
            }
            k1[0] = x[3];
            k1[1] = x[4];
            k1[2] = x[5];
            k1[3] = a.a1;
            k1[4] = a.a2;
            k1[5] = a.a3;
            for (int j = 0; j < 6; j++) xs[j] = x[j] + h2 * k1[j];
            deriv(xs, p, c, k2);
            for (int j = 0; j < 6; j++) xs[j] = x[j] + h2 * k2[j];
            deriv(xs, p, c, k3);
            for (int j = 0; j < 6; j++) xs[j] = x[j] + dt * k3[j];
            deriv(xs, p, c, k4);
            for (int j = 0; j < 6; j++) x[j] = x[j] + (dt / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        double *r = res + N_FIELDS * cell;
        r[0] = pk2;
        r[1] = pk3;
        r[2] = maxq2;
        r[3] = maxdev;
        r[4] = zmin;
        r[5] = zmax;
        r[6] = (double)nout;
        r[7] = (double)last_out;
        r[8] = (double)ns;
        r[9] = (double)stopped;
        r[10] = (double)first_fail;
    }
}

/* An importable module, so that the package finds this library where the build put it; the functions
 * above are called through ctypes (kernel.py). */
static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_kernel", "The compiled closed loop (see kernel.py).",
                                    -1, NULL};

PyMODINIT_FUNC PyInit__kernel(void) { return PyModule_Create(&module); }
