/*
 * One width of the lane kernel, included by _kernel.c once per width W with SUFFIX, VSIN, VCOS, VEXP
 * defined: W cells ("lanes") advance in lock step, every scalar of the closed loop a vector of W
 * doubles.  W = 1 is the portable build and the single-trajectory functions; W = 4 (AVX2) and W = 8
 * (AVX-512) call glibc's vector maths (libmvec).  The equations are those of kernel.py's references
 * (model/ and control/controllers.py), term for term.
 */
#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define FN(name) CAT(name, SUFFIX)
#define VD FN(vd)
#define VL FN(vl)

typedef double VD __attribute__((vector_size(8 * W)));
typedef long long VL __attribute__((vector_size(8 * W)));

static inline VD FN(bc)(double v) { return (VD){0} + v; }
static inline VD FN(sel)(VL m, VD a, VD b) { return (VD)(((VL)a & m) | ((VL)b & ~m)); }
static inline VD FN(vabs)(VD a) { return FN(sel)(a < 0.0, -a, a); }
static inline VD FN(vmin)(VD a, VD b) { return FN(sel)(a < b, a, b); }
static inline VD FN(vmax)(VD a, VD b) { return FN(sel)(a > b, a, b); }
static inline VD FN(vsqrt)(VD a) {
    VD r;
    for (int l = 0; l < W; l++) r[l] = sqrt(a[l]);
    return r;
}
static inline int FN(any)(VL m) {
    long long r = 0;
    for (int l = 0; l < W; l++) r |= m[l];
    return r != 0;
}

/* tanh with one exp (measured 17% faster per cell than tanh; |error| ~1e-16); exactly +-1 where tanh
 * rounds to +-1 (|z| > 19.1) */
static inline VD FN(vtanh)(VD z) {
    VD az = FN(vmin)(FN(vabs)(z), FN(bc)(20.0));
    VD e = VEXP(-2.0 * az);
    VD r = (1.0 - e) / (1.0 + e);
    r = FN(sel)(FN(vabs)(z) > 20.0, FN(bc)(1.0), r);
    return FN(sel)(z >= 0.0, r, -r);
}

typedef struct {
    VD c1, s1, c2, s2, c3, s3, c12, s12, c123, s123, c23, s23;
} FN(Trig);

/* six transcendental calls; the sums of angles by the addition theorems (rounding ~1e-16) */
static inline FN(Trig) FN(trig)(const VD *x) {
    FN(Trig) t;
    t.c1 = VCOS(x[0]);
    t.s1 = VSIN(x[0]);
    t.c2 = VCOS(x[1]);
    t.s2 = VSIN(x[1]);
    t.c3 = VCOS(x[2]);
    t.s3 = VSIN(x[2]);
    t.c12 = t.c1 * t.c2 - t.s1 * t.s2;
    t.s12 = t.s1 * t.c2 + t.c1 * t.s2;
    t.c123 = t.c12 * t.c3 - t.s12 * t.s3;
    t.s123 = t.s12 * t.c3 + t.c12 * t.s3;
    t.c23 = t.c2 * t.c3 - t.s2 * t.s3;
    t.s23 = t.s2 * t.c3 + t.c2 * t.s3;
    return t;
}

/* each lane's plant, controller and perturbation, gathered once per block */
typedef struct {
    VD p[N_PLANT];
    VD c[N_CTRL];
    VD r[N_PERT];
    const double *tab[W]; /* each lane's tracking table (the doubles after its controller vector) */
} FN(Lanes);

/* Eq. 8: the foot's torque on the shank, u1 = -M_a(theta), theta = (q1 - pi/2) + theta*; and its slope */
static inline VD FN(foot)(VD q1, const VD *ak, VD *slope) {
    VD kp = ak[0], kd = ak[1], thp = ak[2], thd = ak[3], th0 = ak[4], beta = ak[5], thstar = ak[6];
    VD th = q1 - HALF_PI + thstar;
    VD tz = FN(vtanh)(0.5 * ((th - th0) / beta));
    VD S = 0.5 * (1.0 + tz);
    if (slope) { /* -dM_a/dtheta: dS/dtheta = S (1 - S) / beta */
        VD dS = S * (1.0 - S) / beta;
        *slope = -((1.0 - S) * kp + S * kd + dS * (kd * (th - thd) - kp * (th - thp)));
    }
    return -((1.0 - S) * kp * (th - thp) + S * kd * (th - thd));
}

/* the tracking law of one lane at time tt (control/tracking.py's TrackingLaw, term for term): the table's
 * knot i is the last with t_i <= tt (capped at n - 2), w = (tt - t_i) / (t_{i+1} - t_i) (0 before t_0),
 * each column interpolated as (1 - w) Y_i + w Y_{i+1}; after the last knot the upright LQR */
static inline void FN(track1)(const double *x, const double *T, int64_t n, const double *kup, double sat, double tt,
                              double *o2, double *o3) {
    double u[2];
    if (tt > T[(n - 1) * TAB_ROW]) {
        const double up[6] = {HALF_PI, 0.0, 0.0, 0.0, 0.0, 0.0};
        for (int r = 0; r < 2; r++) {
            double acc = kup[6 * r] * (x[0] - up[0]);
            for (int j = 1; j < 6; j++) acc += kup[6 * r + j] * (x[j] - up[j]);
            u[r] = -acc;
        }
    } else {
        int64_t i = 0;
        if (tt >= T[0]) {
            /* a first guess from the mean spacing, then exactly the last knot at or before tt */
            double h = (T[(n - 1) * TAB_ROW] - T[0]) / (double)(n - 1);
            i = h > 0.0 ? (int64_t)((tt - T[0]) / h) : 0;
            if (i > n - 2) i = n - 2;
            if (i < 0) i = 0;
            while (i < n - 2 && T[(i + 1) * TAB_ROW] <= tt) i++;
            while (i > 0 && T[i * TAB_ROW] > tt) i--;
        }
        const double *a = T + i * TAB_ROW, *b = a + TAB_ROW;
        double w = tt < T[0] ? 0.0 : (tt - a[0]) / (b[0] - a[0]);
        double e[6];
        for (int j = 0; j < 6; j++) e[j] = ((1.0 - w) * a[1 + j] + w * b[1 + j]) - x[j];
        for (int r = 0; r < 2; r++) {
            double acc = ((1.0 - w) * a[9 + 6 * r] + w * b[9 + 6 * r]) * e[0];
            for (int j = 1; j < 6; j++) acc += ((1.0 - w) * a[9 + 6 * r + j] + w * b[9 + 6 * r + j]) * e[j];
            u[r] = ((1.0 - w) * a[7 + r] + w * b[7 + r]) + acc;
        }
    }
    *o2 = fmin(fmax(u[0], -sat), sat);
    *o3 = fmin(fmax(u[1], -sat), sat);
}

/* [u2, u3] of the law before saturation (controllers.py), from the measured state xm (its trig tm), the
 * integrator states z and the time tt */
static inline void FN(control)(const VD *xm, const FN(Trig) * t, const VD *z, const FN(Lanes) * L, double tt,
                               VD *u2, VD *u3) {
    const VD *c = L->c;
    const VD *k = c + C_GAINS;
    VD q1 = xm[0], q2 = xm[1], q3 = xm[2], d1 = xm[3], d2 = xm[4], d3 = xm[5];
    VD e1 = q1 - HALF_PI;
    VD zero = FN(bc)(0.0);
    VL is_mbc = c[C_CODE] == (double)CTRL_MBC, is_lin = c[C_CODE] == (double)CTRL_LINEAR;
    VD a2 = zero, a3 = zero;
    if (FN(any)(is_mbc)) {
        /* the momentum terms (Eq. 13-14) with the controller's model */
        VD p1 = c[C_PHI], p2 = c[C_PHI + 1], p3 = c[C_PHI + 2];
        VD p4 = c[C_PHI + 3], p5 = c[C_PHI + 4], p6 = c[C_PHI + 5];
        VD l1 = c[C_L1], l2 = c[C_L2], g = c[C_G];
        VD w1 = d1, w2 = d1 + d2, w3 = w2 + d3;
        VD r1 = p2 + l1 * p3 * t->c2 + l1 * p5 * t->c23;
        VD r2 = p4 + l1 * p3 * t->c2 + l2 * p5 * t->c3;
        VD r3 = p6 + l1 * p5 * t->c23 + l2 * p5 * t->c3;
        VD Lm = r1 * w1 + r2 * w2 + r3 * w3;
        VD Lp = -g * (p1 * t->c1 + p3 * t->c12 + p5 * t->c123);
        VD Lpp = g * (w1 * t->s1 * p1 + w2 * t->s12 * p3 + w3 * t->s123 * p5);
        /* with the foot in the momentum terms: L' gains the foot's torque u1, L'' its rate du1/dt */
        VL foot_in = c[C_FOOT_IN_MOMENTUM] != 0.0;
        if (FN(any)(foot_in)) {
            VD slope;
            VD u1m = FN(foot)(q1, c + C_ANKLE, &slope);
            Lp = FN(sel)(foot_in, Lp + u1m, Lp);
            Lpp = FN(sel)(foot_in, Lpp + slope * d1, Lpp);
        }
        /* the third condition: the link-velocity component along the null space of [L; L''] (Appendix 1),
         * nu = (r x s) . omega / (|r| |s|) with r, s the coefficients of omega in L and L'' */
        VD nu = zero;
        if (FN(any)((c[C_KNU] != 0.0) | (c[C_KNU + 1] != 0.0))) {
            VD s1_ = g * p1 * t->s1, s2_ = g * p3 * t->s12, s3_ = g * p5 * t->s123;
            VD n1 = r2 * s3_ - r3 * s2_, n2 = r3 * s1_ - r1 * s3_, n3 = r1 * s2_ - r2 * s1_;
            VD rn = r1 * r1 + r2 * r2 + r3 * r3, sn = s1_ * s1_ + s2_ * s2_ + s3_ * s3_;
            nu = FN(sel)(sn > 0.0, (n1 * w1 + n2 * w2 + n3 * w3) / (FN(vsqrt)(rn) * FN(vsqrt)(sn)), nu);
        }
        /* gravity compensation G2, G3 (pendulum.gravity) */
        VD g2 = g * p3 * t->c12, g3 = g * p5 * t->c123;
        VD mbc2 = k[0] * Lm + k[1] * Lp + k[2] * Lpp + k[6] * e1 + (g2 + g3) + c[C_KNU] * nu;
        VD mbc3 = k[3] * Lm + k[4] * Lp + k[5] * Lpp + k[7] * q2 + g3 + c[C_KNU + 1] * nu;
        a2 = FN(sel)(is_mbc, mbc2, a2);
        a3 = FN(sel)(is_mbc, mbc3, a3);
    }
    VL is_trk = c[C_CODE] == (double)CTRL_TRACK;
    if (FN(any)(is_trk)) {
        VD tr2 = zero, tr3 = zero;
        for (int l = 0; l < W; l++) {
            if (c[C_CODE][l] != (double)CTRL_TRACK) continue;
            double xl[6] = {q1[l], q2[l], q3[l], d1[l], d2[l], d3[l]}, kup[12], o2, o3;
            for (int j = 0; j < 12; j++) kup[j] = k[j][l];
            FN(track1)(xl, L->tab[l], (int64_t)c[C_TAB_N][l], kup, c[C_SAT][l], tt, &o2, &o3);
            tr2[l] = o2;
            tr3[l] = o3;
        }
        a2 = FN(sel)(is_trk, tr2, a2);
        a3 = FN(sel)(is_trk, tr3, a3);
    }
    if (FN(any)(is_lin)) {
        VD lin2 = -(e1 * k[0] + q2 * k[1] + q3 * k[2]) - (d1 * k[6] + d2 * k[7] + d3 * k[8]);
        VD lin3 = -(e1 * k[3] + q2 * k[4] + q3 * k[5]) - (d1 * k[9] + d2 * k[10] + d3 * k[11]);
        a2 = FN(sel)(is_lin, lin2, a2);
        a3 = FN(sel)(is_lin, lin3, a3);
    }
    /* integral action, u += KI z (the linear law's KI is packed with its minus sign) */
    const VD *ki = c + C_KI;
    *u2 = a2 + ki[0] * z[0] + ki[1] * z[1] + ki[2] * z[2];
    *u3 = a3 + ki[3] * z[0] + ki[4] * z[1] + ki[5] * z[2];
}

typedef struct {
    VD a1, a2, a3; /* qdd */
    VD u1, u2, u3; /* the foot's torque and the saturated actuator torques */
} FN(Accel);

/* qdd of the plant (Plant.accel) for actuator torques [u2, u3] and external joint torques ext */
static inline FN(Accel) FN(accel)(const VD *x, const FN(Trig) * t, const VD *p, VD u2, VD u3, const VD *ext) {
    FN(Accel) r;
    VD p1 = p[P_PHI], p2 = p[P_PHI + 1], p3 = p[P_PHI + 2];
    VD p4 = p[P_PHI + 3], p5 = p[P_PHI + 4], p6 = p[P_PHI + 5];
    VD l1 = p[P_L1], l2 = p[P_L2], g = p[P_G];
    VD q1 = x[0], d1 = x[3], d2 = x[4], d3 = x[5];
    VD w1 = d1, w2 = d1 + d2, w3 = w2 + d3;
    VD lim = p[P_LIMIT];
    u2 = FN(vmin)(FN(vmax)(u2, -lim), lim);
    u3 = FN(vmin)(FN(vmax)(u3, -lim), lim);
    /* gravity (pendulum.gravity) */
    VD g1 = g * p1 * t->c1, g2 = g * p3 * t->c12, g3 = g * p5 * t->c123;
    VD G1 = g1 + g2 + g3, G2 = g2 + g3, G3 = g3;
    /* foot (ankle.Ankle.torque) */
    VD u1 = FN(sel)(p[P_FLAGS] != 0.0, FN(foot)(q1, p + P_ANKLE, 0), FN(bc)(0.0));
    /* non-nominal terms (friction.torque) */
    VD xs = q1 - (HALF_PI + p[P_QR]);
    VD s = 0.5 * (1.0 + FN(vtanh)(0.5 * (xs / p[P_QR_W])));
    VD f1 = FN(sel)(p[P_FLAGS + 1] != 0.0, ((1.0 - s) * p[P_FR] + s * p[P_FR + 1]) * d1, FN(bc)(0.0));
    VD zero = FN(bc)(0.0);
    VL visc = p[P_FLAGS + 2] != 0.0, coul = p[P_FLAGS + 3] != 0.0, bias = p[P_FLAGS + 4] != 0.0;
    VD f2 = FN(sel)(visc, p[P_FR + 2] * d2, zero);
    VD f3 = FN(sel)(visc, p[P_FR + 3] * d3, zero);
    f2 = f2 + FN(sel)(coul, p[P_FR + 4] * FN(vtanh)(0.5 * d2 / p[P_SGN_W]), zero);
    f3 = f3 + FN(sel)(coul, p[P_FR + 5] * FN(vtanh)(0.5 * d3 / p[P_SGN_W]), zero);
    f2 = f2 + FN(sel)(bias, p[P_FR + 6], zero);
    f3 = f3 + FN(sel)(bias, p[P_FR + 7], zero);
    /* Coriolis (pendulum.coriolis) */
    VD a_ = l1 * p3, b_ = l1 * p5, c_ = l2 * p5;
    VD h1 = -a_ * t->s2 * w2 * w2 - b_ * t->s23 * w3 * w3;
    VD h2 = a_ * t->s2 * w1 * w1 - c_ * t->s3 * w3 * w3;
    VD h3 = b_ * t->s23 * w1 * w1 + c_ * t->s3 * w2 * w2;
    VD H1 = h1 + h2 + h3, H2 = h2 + h3, H3 = h3;
    /* mass matrix (pendulum.mass_matrix) */
    VD m12 = a_ * t->c2, m13 = b_ * t->c23, m23 = c_ * t->c3;
    VD M33 = p6, M23 = m23 + p6, M13 = m13 + m23 + p6;
    VD M22 = p4 + 2.0 * m23 + p6;
    VD M12 = m12 + m13 + p4 + 2.0 * m23 + p6;
    VD M11 = p2 + p4 + p6 + 2.0 * (m12 + m13 + m23);
    /* the knee's mechanical stop (plant.knee_stop): a one-sided spring-damper beyond its angle */
    VD pen = x[1] - p[P_KSTOP];
    VD fstop = FN(vmax)(p[P_KSTOP + 1] * pen + p[P_KSTOP + 2] * d2, zero);
    VD kstop = FN(sel)((pen > 0.0) & (p[P_KSTOP + 1] > 0.0), -fstop, zero);
    VD b0 = u1 - f1 - H1 - G1 + ext[0], b1 = u2 - f2 - H2 - G2 + ext[1] + kstop, b2 = u3 - f3 - H3 - G3 + ext[2];
    /* closed-form symmetric solve (pendulum.solve3) */
    VD A = M22 * M33 - M23 * M23, B = M13 * M23 - M12 * M33, C = M12 * M23 - M13 * M22;
    VD D = M11 * M33 - M13 * M13, E = M12 * M13 - M11 * M23, F = M11 * M22 - M12 * M12;
    VD det = M11 * A + M12 * B + M13 * C;
    r.a1 = (A * b0 + B * b1 + C * b2) / det;
    r.a2 = (B * b0 + D * b1 + E * b2) / det;
    r.a3 = (C * b0 + E * b1 + F * b2) / det;
    r.u1 = u1;
    r.u2 = u2;
    r.u3 = u3;
    return r;
}

/* ZMP (Model.zmp, m, anterior-positive) and L (Eq. 13) of the plant at state x with accelerations a */
static inline void FN(zmp_momentum)(const VD *x, const FN(Trig) * t, const VD *p, const FN(Accel) * a, VD *zmp,
                                    VD *Lout, VD *Fz) {
    VD p1 = p[P_PHI], p2 = p[P_PHI + 1], p3 = p[P_PHI + 2];
    VD p4 = p[P_PHI + 3], p5 = p[P_PHI + 4], p6 = p[P_PHI + 5];
    VD l1 = p[P_L1], l2 = p[P_L2], g = p[P_G];
    VD d1 = x[3], d2 = x[4], d3 = x[5];
    VD w1 = d1, w2 = d1 + d2, w3 = w2 + d3;
    VD r1 = p2 + l1 * p3 * t->c2 + l1 * p5 * t->c23;
    VD r2 = p4 + l1 * p3 * t->c2 + l2 * p5 * t->c3;
    VD r3 = p6 + l1 * p5 * t->c23 + l2 * p5 * t->c3;
    VD Lm = r1 * w1 + r2 * w2 + r3 * w3;
    /* tau = dL/dt - L', dP = d^2/dt^2 sum m_k C_k */
    VD wd1 = a->a1, wd2 = a->a1 + a->a2, wd3 = wd2 + a->a3;
    VD dc2 = -t->s2 * d2, dc3 = -t->s3 * d3, dc23 = -t->s23 * (d2 + d3);
    VD dr1 = l1 * p3 * dc2 + l1 * p5 * dc23;
    VD dr2 = l1 * p3 * dc2 + l2 * p5 * dc3;
    VD dr3 = l1 * p5 * dc23 + l2 * p5 * dc3;
    VD Ldot = r1 * wd1 + r2 * wd2 + r3 * wd3 + dr1 * w1 + dr2 * w2 + dr3 * w3;
    VD Lp0 = -g * (p1 * t->c1 + p3 * t->c12 + p5 * t->c123);
    VD tau = Ldot - Lp0;
    VD ax = p1 * (-t->s1 * wd1 - t->c1 * w1 * w1) + p3 * (-t->s12 * wd2 - t->c12 * w2 * w2) +
            p5 * (-t->s123 * wd3 - t->c123 * w3 * w3);
    VD ay = p1 * (t->c1 * wd1 - t->s1 * w1 * w1) + p3 * (t->c12 * wd2 - t->s12 * w2 * w2) +
            p5 * (t->c123 * wd3 - t->s123 * w3 * w3);
    *zmp = -(tau - p[P_H] * ax) / (ay + p[P_MASS] * g);
    *Lout = Lm;
    if (Fz) *Fz = ay + p[P_MASS] * g; /* the vertical reaction of the ground on the feet (N) */
}

/* external joint torques of the pushes at time t: pulse i acts on joint r[R_PUSH+4i] with amplitude
 * r[R_PUSH+4i+3] for t in [t0, t0 + width) */
static inline void FN(pushes)(VD t, const FN(Lanes) * L, VD *ext) {
    VD zero = FN(bc)(0.0);
    ext[0] = ext[1] = ext[2] = zero;
    for (int i = 0; i < MAX_PUSHES; i++) {
        const VD *q = L->r + R_PUSH + 4 * i;
        VL on = (t >= q[1]) & (t < q[1] + q[2]) & (L->r[R_NPUSH] > (double)i);
        for (int j = 0; j < 3; j++) ext[j] = ext[j] + FN(sel)(on & (q[0] == (double)j), q[3], zero);
    }
}

/* The whole state of a block of W lanes. */
typedef struct {
    VD x[6];  /* q, qdot */
    VD z[3];  /* integrator states: integrals of q - q0 */
    VD ua[2]; /* the lagged actuator torques (lag on) */
    VD nz[8]; /* this step's measurement (6) and torque (2) noise */
    VD hx[DELAY_RING][6], hf[DELAY_RING][6]; /* past samples and their rates (delay on) */
} FN(Block);

/* the state the controller sees at t = step*dt + s*dt (s in {0, 0.5, 1}): x itself, or the state
 * `delay` steps ago (cubic Hermite between the samples), plus this step's measurement noise */
static inline void FN(measured)(const FN(Block) * B, const FN(Lanes) * L, const VD *x, int64_t step, double s,
                                double dt, int delayed, int noisy, VD *xm) {
    if (!delayed) {
        for (int j = 0; j < 6; j++) xm[j] = x[j];
    } else {
        /* per-lane delays (in steps); a lane without delay reads its own stage state */
        for (int l = 0; l < W; l++) {
            int64_t d = (int64_t)L->r[R_DELAY][l];
            if (d <= 0) {
                for (int j = 0; j < 6; j++) xm[j][l] = x[j][l];
                continue;
            }
            int64_t a = step - d, b = a + 1;
            double th = s;
            double xa[6], fa[6], xb[6], fb[6];
            for (int j = 0; j < 6; j++) {
                int64_t ia = a < 0 ? 0 : a, ib = b < 0 ? 0 : b;
                /* before t = 0 the system was at rest at its initial state: the ring's first entry */
                xa[j] = B->hx[ia % DELAY_RING][j][l];
                fa[j] = a < 0 ? 0.0 : B->hf[ia % DELAY_RING][j][l];
                xb[j] = B->hx[ib % DELAY_RING][j][l];
                fb[j] = b < 0 ? 0.0 : B->hf[ib % DELAY_RING][j][l];
            }
            if (th == 0.0) {
                for (int j = 0; j < 6; j++) xm[j][l] = xa[j];
            } else if (th == 1.0) {
                for (int j = 0; j < 6; j++) xm[j][l] = xb[j];
            } else {
                double h00 = 2 * th * th * th - 3 * th * th + 1, h10 = th * th * th - 2 * th * th + th;
                double h01 = -2 * th * th * th + 3 * th * th, h11 = th * th * th - th * th;
                for (int j = 0; j < 6; j++)
                    xm[j][l] = h00 * xa[j] + h10 * dt * fa[j] + h01 * xb[j] + h11 * dt * fb[j];
            }
        }
    }
    if (noisy)
        for (int j = 0; j < 6; j++) xm[j] = xm[j] + B->nz[j];
}

/* the closed loop's rates at x (and z) at time t: k = [qdot, qdd], kz = zdot; the sample's outputs in a */
static inline FN(Accel)
    FN(stage)(const FN(Block) * B, const FN(Lanes) * L, const VD *x, const VD *z, int64_t step, double s, double dt,
              int delayed, int noisy, int lagged, int pushed, int integrating, VD *k, VD *kz, FN(Trig) * tout,
              VD *cmd) {
    FN(Trig) t = FN(trig)(x);
    VD xm[6];
    FN(measured)(B, L, x, step, s, dt, delayed, noisy, xm);
    FN(Trig) tm = (delayed || noisy) ? FN(trig)(xm) : t;
    VD u2, u3;
    FN(control)(xm, &tm, z, L, (step + s) * dt, &u2, &u3);
    VD uc2 = u2, uc3 = u3;
    if (cmd) {
        cmd[0] = u2;
        cmd[1] = u3;
    }
    if (lagged) {
        /* a lagging lane's actuators apply their lagged torques, held over the step */
        VL on = L->r[R_LAG] < 1.0;
        u2 = FN(sel)(on, B->ua[0], u2);
        u3 = FN(sel)(on, B->ua[1], u3);
    }
    if (noisy) {
        u2 = u2 + B->nz[6];
        u3 = u3 + B->nz[7];
    }
    VD ext[3] = {FN(bc)(0.0), FN(bc)(0.0), FN(bc)(0.0)};
    if (pushed) {
        VD tp;
        for (int l = 0; l < W; l++) tp[l] = ((double)(step + (int64_t)L->r[R_STEP0][l]) + s) * dt;
        FN(pushes)(tp, L, ext);
    }
    FN(Accel) a = FN(accel)(x, &t, L->p, u2, u3, ext);
    k[0] = x[3];
    k[1] = x[4];
    k[2] = x[5];
    k[3] = a.a1;
    k[4] = a.a2;
    k[5] = a.a3;
    if (integrating) {
        /* clamping anti-windup: the integrators hold while either command is at the controller's limit */
        VD ul = L->c[C_ULIM];
        VL sat = (FN(vabs)(uc2) >= ul) | (FN(vabs)(uc3) >= ul);
        kz[0] = FN(sel)(sat, FN(bc)(0.0), xm[0] - HALF_PI);
        kz[1] = FN(sel)(sat, FN(bc)(0.0), xm[1]);
        kz[2] = FN(sel)(sat, FN(bc)(0.0), xm[2]);
        /* an integral at its limit does not grow outwards (the step's clamp then only trims overshoot) */
        VD zl = L->c[C_ILIM];
        for (int j = 0; j < 3; j++)
            kz[j] = FN(sel)((FN(vabs)(z[j]) >= zl) & (kz[j] * z[j] > 0.0), FN(bc)(0.0), kz[j]);
    } else {
        kz[0] = kz[1] = kz[2] = FN(bc)(0.0);
    }
    if (tout) *tout = t;
    return a;
}

static inline uint64_t FN(mix)(uint64_t v) { /* splitmix64's finaliser */
    v += 0x9E3779B97F4A7C15ULL;
    v = (v ^ (v >> 30)) * 0xBF58476D1CE4E5B9ULL;
    v = (v ^ (v >> 27)) * 0x94D049BB133111EBULL;
    return v ^ (v >> 31);
}

/* this step's noise: standard normals from a counter-based hash of (seed, step, channel), scaled; the
 * same for any block, width or thread (Box-Muller on two 53-bit uniforms) */
static inline void FN(draw_noise)(FN(Block) * B, const FN(Lanes) * L, int64_t step) {
    for (int l = 0; l < W; l++) {
        uint64_t seed = (uint64_t)L->r[R_SEED][l];
        int64_t s0 = (int64_t)L->r[R_STEP0][l];
        double sd[8];
        for (int j = 0; j < 3; j++) sd[j] = L->r[R_NOISE_Q][l];
        for (int j = 3; j < 6; j++) sd[j] = L->r[R_NOISE_QD][l];
        sd[6] = sd[7] = L->r[R_NOISE_U][l];
        for (int j = 0; j < 8; j += 2) {
            uint64_t h1 = FN(mix)(seed * 0xD1B54A32D192ED03ULL ^ FN(mix)((uint64_t)(step + s0) * 8 + (uint64_t)j));
            uint64_t h2 = FN(mix)(h1 ^ 0x8CB92BA72F3D8DD7ULL);
            double u1 = ((double)(h1 >> 11) + 0.5) * (1.0 / 9007199254740992.0);
            double u2 = ((double)(h2 >> 11) + 0.5) * (1.0 / 9007199254740992.0);
            double rad = sqrt(-2.0 * log(u1));
            B->nz[j][l] = sd[j] * rad * cos(2.0 * M_PI * u2);
            B->nz[j + 1][l] = sd[j + 1] * rad * sin(2.0 * M_PI * u2);
        }
    }
}

/* Run W lanes from X0 (W rows of 6) to the end or until every lane stopped; res gets W rows of N_FIELDS.
 * With rec (W = 1 only), every `every`-th sample is written as a row of N_REC. */
static void FN(run_block)(const double *X0, const FN(Lanes) * L, const double *s, double *res, double *rec,
                          int64_t every) {
    double dt = s[S_DT];
    int64_t n_steps = (int64_t)s[S_STEPS];
    double band = s[S_BAND], destab = s[S_DESTAB], hyper = s[S_HYPER];
    int early_stop = s[S_EARLY] != 0.0, stop_at_failure = s[S_STOP_AT_FAILURE] != 0.0;
    double rest_speed = s[S_REST_SPEED], rest_margin = s[S_REST_MARGIN], rest_torque = s[S_REST_TORQUE];
    double fail_torque = s[S_FAIL_TORQUE];
    double zmp_min_fz = s[S_ZMP_MIN_FZ];
    double h2 = 0.5 * dt;
    static __thread FN(Block) B; /* per thread: the delay ring is large */
    int delayed = 0, noisy = 0, lagged = 0, pushed = 0, integrating = 0, can_rest[W];
    double rest_from[W];
    for (int l = 0; l < W; l++) {
        delayed |= L->r[R_DELAY][l] > 0.0;
        noisy |= L->r[R_NOISE_Q][l] > 0.0 || L->r[R_NOISE_QD][l] > 0.0 || L->r[R_NOISE_U][l] > 0.0;
        lagged |= L->r[R_LAG][l] < 1.0;
        pushed |= L->r[R_NPUSH][l] > 0.0;
        int integ = 0;
        for (int j = 0; j < 6; j++) integ |= L->c[C_KI + j][l] != 0.0;
        integrating |= integ;
        /* at rest is final only for a static law: an integrator keeps moving the equilibrium, and a
         * tracking law's reference moves until its table ends */
        can_rest[l] = !integ;
        rest_from[l] = -INFINITY;
        if (L->c[C_CODE][l] == (double)CTRL_TRACK)
            rest_from[l] = L->tab[l][((int64_t)L->c[C_TAB_N][l] - 1) * TAB_ROW];
    }
    VD x[6], z[3], xs[6], zs[3], k1[6], k2[6], k3[6], k4[6], kz1[3], kz2[3], kz3[3], kz4[3];
    for (int j = 0; j < 6; j++)
        for (int l = 0; l < W; l++) x[j][l] = X0[6 * l + j];
    z[0] = z[1] = z[2] = FN(bc)(0.0);
    B.ua[0] = L->r[R_UA0];
    B.ua[1] = L->r[R_UA0 + 1];
    for (int j = 0; j < 8; j++) B.nz[j] = FN(bc)(0.0);
    if (delayed)
        for (int j = 0; j < 6; j++) {
            B.hx[0][j] = x[j];
            B.hf[0][j] = FN(bc)(0.0);
        }
    double pk2[W], pk3[W], maxq2[W], maxdev[W], zmin[W], zmax[W], fdev[W], fspeed[W], pkw[W];
    int64_t nout[W], last_out[W], first_fail[W], ns[W], stopped[W];
    int active[W], n_active = W;
    for (int l = 0; l < W; l++) {
        pk2[l] = pk3[l] = maxdev[l] = 0.0;
        maxq2[l] = -INFINITY;
        zmin[l] = INFINITY;
        zmax[l] = -INFINITY;
        nout[l] = ns[l] = 0;
        last_out[l] = first_fail[l] = -1;
        stopped[l] = n_steps;
        active[l] = 1;
        fdev[l] = fspeed[l] = pkw[l] = 0.0;
    }
    VD lagk = L->r[R_LAG];
    for (int64_t step = 0; step <= n_steps; step++) {
        if (noisy) FN(draw_noise)(&B, L, step);
        if (lagged) {
            /* the command at the sample; the actuators follow it by u <- u + k (u_cmd - u) */
            VD xm[6], u2c, u3c;
            FN(measured)(&B, L, x, step, 0.0, dt, delayed, noisy, xm);
            FN(Trig) tm = FN(trig)(xm);
            FN(control)(xm, &tm, z, L, step * dt, &u2c, &u3c);
            B.ua[0] = B.ua[0] + lagk * (u2c - B.ua[0]);
            B.ua[1] = B.ua[1] + lagk * (u3c - B.ua[1]);
        }
        /* the sample at t = step * dt; its evaluation is also RK4's first stage */
        FN(Trig) t;
        VD cmd[2];
        FN(Accel) a =
            FN(stage)(&B, L, x, z, step, 0.0, dt, delayed, noisy, lagged, pushed, integrating, k1, kz1, &t, cmd);
        VD zmp, Lm, Fz;
        FN(zmp_momentum)(x, &t, L->p, &a, &zmp, &Lm, &Fz);
        if (delayed) {
            int64_t slot = step % DELAY_RING;
            for (int j = 0; j < 6; j++) {
                B.hx[slot][j] = x[j];
                B.hf[slot][j] = k1[j];
            }
        }
        if (rec && step % every == 0) {
            double *row = rec + N_REC * (step / every);
            for (int j = 0; j < 6; j++) row[j] = x[j][0];
            for (int j = 0; j < 3; j++) row[6 + j] = z[j][0];
            row[9] = a.u1[0];
            row[10] = a.u2[0];
            row[11] = a.u3[0];
            row[12] = a.a1[0];
            row[13] = a.a2[0];
            row[14] = a.a3[0];
            row[15] = zmp[0];
            row[16] = Lm[0];
            row[17] = cmd[0][0];
            row[18] = cmd[1][0];
        }
        for (int l = 0; l < W; l++) {
            if (!active[l]) continue;
            double heel = L->p[P_HEEL][l], toe = L->p[P_TOE][l];
            double au2 = fabs(a.u2[l]), au3 = fabs(a.u3[l]), zl = zmp[l];
            double q1 = x[0][l], q2 = x[1][l], q3 = x[2][l];
            if (au2 > pk2[l]) pk2[l] = au2;
            if (au3 > pk3[l]) pk3[l] = au3;
            if (q2 > maxq2[l]) maxq2[l] = q2;
            double dev = fmax(fmax(fabs(q1 - HALF_PI), fabs(q2)), fabs(q3));
            double speed = fmax(fmax(fabs(x[3][l]), fabs(x[4][l])), fabs(x[5][l]));
            if (dev > maxdev[l]) maxdev[l] = dev;
            /* the actuated joints' speed, which the device's speed limit bounds (the ankle is passive) */
            double w = fmax(fabs(x[4][l]), fabs(x[5][l]));
            if (w > pkw[l]) pkw[l] = w;
            if (zl < zmin[l]) zmin[l] = zl;
            if (zl > zmax[l]) zmax[l] = zl;
            /* with a threshold on the vertical reaction, an unloaded foot's ZMP is not judged */
            int inside = (zl >= heel && zl <= toe) || Fz[l] < zmp_min_fz;
            if (!inside) nout[l]++;
            if (dev > band) last_out[l] = step;
            ns[l]++;
            fdev[l] = dev;
            fspeed[l] = speed;
            int failed = q2 >= hyper || !inside || dev > destab || au2 > fail_torque || au3 > fail_torque;
            if (failed && first_fail[l] < 0) first_fail[l] = step;
            if (step == n_steps) continue;
            int stop = stop_at_failure && failed;
            if (early_stop && !stop) {
                if (dev > destab)
                    stop = 1;
                else if (can_rest[l] && step * dt > rest_from[l] && dev < band - rest_margin && speed < rest_speed && q2 < hyper - rest_margin &&
                         au2 < pk2[l] - rest_torque && au3 < pk3[l] - rest_torque && inside)
                    stop = 1;
            }
            if (stop) {
                stopped[l] = step;
                active[l] = 0;
                n_active--;
            }
        }
        if (step == n_steps || n_active == 0) break;
        /* RK4 over [t, t + dt] of the state and the integrators */
        for (int j = 0; j < 6; j++) xs[j] = x[j] + h2 * k1[j];
        for (int j = 0; j < 3; j++) zs[j] = z[j] + h2 * kz1[j];
        FN(stage)(&B, L, xs, zs, step, 0.5, dt, delayed, noisy, lagged, pushed, integrating, k2, kz2, 0, 0);
        for (int j = 0; j < 6; j++) xs[j] = x[j] + h2 * k2[j];
        for (int j = 0; j < 3; j++) zs[j] = z[j] + h2 * kz2[j];
        FN(stage)(&B, L, xs, zs, step, 0.5, dt, delayed, noisy, lagged, pushed, integrating, k3, kz3, 0, 0);
        for (int j = 0; j < 6; j++) xs[j] = x[j] + dt * k3[j];
        for (int j = 0; j < 3; j++) zs[j] = z[j] + dt * kz3[j];
        FN(stage)(&B, L, xs, zs, step, 1.0, dt, delayed, noisy, lagged, pushed, integrating, k4, kz4, 0, 0);
        for (int j = 0; j < 6; j++) x[j] = x[j] + (dt / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        if (integrating) {
            VD lim = L->c[C_ILIM];
            for (int j = 0; j < 3; j++) {
                VD zn = z[j] + (dt / 6.0) * (kz1[j] + 2.0 * kz2[j] + 2.0 * kz3[j] + kz4[j]);
                z[j] = FN(vmin)(FN(vmax)(zn, -lim), lim);
            }
        }
    }
    for (int l = 0; l < W; l++) {
        double *r = res + N_FIELDS * l;
        r[0] = pk2[l];
        r[1] = pk3[l];
        r[2] = maxq2[l];
        r[3] = maxdev[l];
        r[4] = zmin[l];
        r[5] = zmax[l];
        r[6] = (double)nout[l];
        r[7] = (double)last_out[l];
        r[8] = (double)ns[l];
        r[9] = (double)stopped[l];
        r[10] = (double)first_fail[l];
        r[11] = fdev[l];
        r[12] = fspeed[l];
        r[13] = pkw[l];
    }
}

/* cells [0, n) in blocks of W; a short last block is padded with copies of its last cell, so that every
 * cell runs in a full block of the same width whatever the batch */
static void FN(run_cells)(int64_t n, const double *X0, const double *P, const double *C, const double *R,
                          const int64_t *pi, const int64_t *ci, const int64_t *ri, const double *s, double *res,
                          int64_t c_stride) {
    FN(Lanes) L;
    double x0[6 * W], rb[N_FIELDS * W];
    for (int64_t b0 = 0; b0 < n; b0 += W) {
        for (int l = 0; l < W; l++) {
            int64_t cell = b0 + l < n ? b0 + l : n - 1;
            for (int j = 0; j < 6; j++) x0[6 * l + j] = X0[6 * cell + j];
            for (int j = 0; j < N_PLANT; j++) L.p[j][l] = P[N_PLANT * pi[cell] + j];
            for (int j = 0; j < N_CTRL; j++) L.c[j][l] = C[c_stride * ci[cell] + j];
            L.tab[l] = C + c_stride * ci[cell] + N_CTRL;
            for (int j = 0; j < N_PERT; j++) L.r[j][l] = R[N_PERT * ri[cell] + j];
        }
        FN(run_block)(x0, &L, s, rb, 0, 1);
        for (int l = 0; l < W && b0 + l < n; l++)
            for (int j = 0; j < N_FIELDS; j++) res[N_FIELDS * (b0 + l) + j] = rb[N_FIELDS * l + j];
    }
}

#undef CAT_
#undef CAT
#undef FN
#undef VD
#undef VL
