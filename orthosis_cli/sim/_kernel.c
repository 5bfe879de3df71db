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
#define P_KSTOP 37 /* 3: knee stop angle (rad), stiffness (Nm/rad; 0: no stop), damping (Nm s/rad) */
#define N_PLANT 40

/* -- the controller vector ---------------------------------------------------------------------------- */
#define CTRL_PASSIVE 0
#define CTRL_MBC 1
#define CTRL_LINEAR 2
#define CTRL_TRACK 3 /* u = sat(u_ref(t) + K(t) (x_ref(t) - x)), after the table the upright LQR in C_GAINS */
#define C_CODE 0
#define C_GAINS 1 /* 12: mbc gains (8), or P (6) and D (6), or the tracking law's upright K (2 x 6), row-major */
#define C_PHI 13  /* 6: the controller's model: Phi_1..Phi_6 (the MBC's momentum and gravity terms) */
#define C_L1 19
#define C_L2 20
#define C_G 21
#define C_KI 22 /* 6: integral gains, u += KI z, z the integrals of q - q0 (2 x 3, rows knee and hip) */
#define C_ILIM 28 /* the integrator states' limit |z_j| (rad s) */
#define C_ULIM 29 /* the controller's torque limit: the integrators hold while a command reaches it */
#define C_KNU 30  /* 2: gains of the third condition, the null-space velocity nu (rows knee and hip) */
#define C_FOOT_IN_MOMENTUM 32 /* 1: the MBC's L' and L'' include the foot's torque */
#define C_ANKLE 33            /* 7: the controller's model of the foot, as P_ANKLE */
#define C_TAB_N 40            /* the tracking law's knots; its table follows the vector (TAB_ROW per knot) */
#define C_SAT 41              /* the tracking law's saturation of each command (Nm) */
#define N_CTRL 42
/* a knot of the tracking law's table: t, x_ref (6), u_ref (2), K (2 x 6, row-major) */
#define TAB_ROW 21

/* -- a perturbation of the run (robustness) ---------------------------------------------------------- */
#define MAX_PUSHES 3
#define R_SEED 0
#define R_NOISE_Q 1  /* std of the measured angles' noise (rad), per step */
#define R_NOISE_QD 2 /* std of the measured speeds' noise (rad/s) */
#define R_NOISE_U 3  /* std of the applied torques' noise (Nm) */
#define R_LAG 4      /* actuator lag k of u <- u + k (u_cmd - u) per step; 1: none */
#define R_DELAY 5    /* the controller sees the state this many steps ago */
#define R_NPUSH 6    /* number of pushes */
#define R_PUSH 7     /* MAX_PUSHES x (joint 0..2, start s, width s, torque Nm) */
/* a run that continues another (a sampled law's period, sim/sampled.py): its first step's index in the
 * whole run, for the noise's counter and the pushes' clock, and the lagged actuators' torques there */
#define R_STEP0 (R_PUSH + 4 * MAX_PUSHES)
#define R_UA0 (R_STEP0 + 1) /* 2 */
#define N_PERT (R_UA0 + 2)
#define DELAY_RING 64 /* the longest delay is DELAY_RING - 2 steps */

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
#define S_FAIL_TORQUE 10 /* an applied torque above this counts as a failure (inf: none) */
#define S_ZMP_MIN_FZ 11  /* the ZMP is judged only while the vertical reaction exceeds this (N; -inf: always) */
#define N_SETTINGS 12

/* -- the result row of okr_run_cells, and the recorded row of okr_run_trajectory --------------------- */
#define N_FIELDS 14
#define N_REC 19

/* the layout, for kernel.py: keep the order of LAYOUT_NAMES there */
static const int64_t LAYOUT[] = {
    P_PHI,    P_L1,       P_L2,        P_G,          P_ANKLE,       P_FR,          P_QR,
    P_QR_W,   P_SGN_W,    P_FLAGS,     P_LIMIT,      P_MASS,        P_H,           P_HEEL,
    P_TOE,    P_KSTOP,    N_PLANT,    CTRL_PASSIVE, CTRL_MBC,    CTRL_LINEAR,   C_CODE,        C_GAINS,
    C_PHI,    C_L1,       C_L2,        C_G,          C_KI,          C_ILIM,        C_ULIM,
    C_KNU,    C_FOOT_IN_MOMENTUM, C_ANKLE, N_CTRL,   MAX_PUSHES,    R_SEED,        R_NOISE_Q,
    R_NOISE_QD, R_NOISE_U, R_LAG,      R_DELAY,      R_NPUSH,       R_PUSH,        N_PERT,
    DELAY_RING, S_DT,     S_STEPS,     S_BAND,       S_DESTAB,      S_HYPER,       S_EARLY,
    S_REST_SPEED, S_REST_MARGIN, S_REST_TORQUE, S_STOP_AT_FAILURE, S_FAIL_TORQUE, S_ZMP_MIN_FZ, N_SETTINGS, N_FIELDS, N_REC,
    CTRL_TRACK, C_TAB_N, C_SAT, TAB_ROW, R_STEP0, R_UA0,
};

int64_t okr_layout(int64_t *out, int64_t n) {
    int64_t m = (int64_t)(sizeof(LAYOUT) / sizeof(LAYOUT[0]));
    for (int64_t i = 0; i < n && i < m; i++) out[i] = LAYOUT[i];
    return m;
}

static const double HALF_PI = 1.57079632679489661923;

/* -- the lane kernel, once per width ------------------------------------------------------------------ */
#define W 1
#define SUFFIX _w1
#define VSIN(x) ((VD){sin((x)[0])})
#define VCOS(x) ((VD){cos((x)[0])})
#define VEXP(x) ((VD){exp((x)[0])})
#include "_kernel_lanes.h"
#undef W
#undef SUFFIX
#undef VSIN
#undef VCOS
#undef VEXP

#if defined(__x86_64__) && defined(__GLIBC__) && defined(ORTHOSIS_LIBMVEC)
#define HAVE_LANES 1
/* glibc's vector maths (libmvec), by the x86-64 vector function ABI's names */
typedef double v4d_ __attribute__((vector_size(32)));
typedef double v8d_ __attribute__((vector_size(64)));
v4d_ _ZGVdN4v_sin(v4d_) __attribute__((target("avx2")));
v4d_ _ZGVdN4v_cos(v4d_) __attribute__((target("avx2")));
v4d_ _ZGVdN4v_exp(v4d_) __attribute__((target("avx2")));
v8d_ _ZGVeN8v_sin(v8d_) __attribute__((target("avx512f")));
v8d_ _ZGVeN8v_cos(v8d_) __attribute__((target("avx512f")));
v8d_ _ZGVeN8v_exp(v8d_) __attribute__((target("avx512f")));

#pragma GCC push_options
#pragma GCC target("avx2")
#define W 4
#define SUFFIX _w4
#define VSIN(x) _ZGVdN4v_sin(x)
#define VCOS(x) _ZGVdN4v_cos(x)
#define VEXP(x) _ZGVdN4v_exp(x)
#include "_kernel_lanes.h"
#undef W
#undef SUFFIX
#undef VSIN
#undef VCOS
#undef VEXP
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx512f")
#define W 8
#define SUFFIX _w8
#define VSIN(x) _ZGVeN8v_sin(x)
#define VCOS(x) _ZGVeN8v_cos(x)
#define VEXP(x) _ZGVeN8v_exp(x)
#include "_kernel_lanes.h"
#undef W
#undef SUFFIX
#undef VSIN
#undef VCOS
#undef VEXP
#pragma GCC pop_options
#else
#define HAVE_LANES 0
#endif

/* the widest lane width this CPU runs (1, 4 or 8); `cap` limits it (for tests and benchmarks) */
int64_t okr_lanes(int64_t cap) {
#if HAVE_LANES
    __builtin_cpu_init();
    if (cap >= 8 && __builtin_cpu_supports("avx512f")) return 8;
    if (cap >= 4 && __builtin_cpu_supports("avx2")) return 4;
#endif
    (void)cap;
    return 1;
}

/* the viability engine (kernel.py: run_cells), cells in blocks of `lanes`; controller rows are `c_stride`
 * doubles apart (N_CTRL and, for a tracking law, its table) */
void okr_run_cells(int64_t n, const double *X0, const double *P, const double *C, const double *R,
                   const int64_t *pi, const int64_t *ci, const int64_t *ri, const double *s, double *res,
                   int64_t lanes, int64_t c_stride) {
#if HAVE_LANES
    if (lanes == 8) {
        run_cells_w8(n, X0, P, C, R, pi, ci, ri, s, res, c_stride);
        return;
    }
    if (lanes == 4) {
        run_cells_w4(n, X0, P, C, R, pi, ci, ri, s, res, c_stride);
        return;
    }
#endif
    (void)lanes;
    run_cells_w1(n, X0, P, C, R, pi, ci, ri, s, res, c_stride);
}

static void lanes1(Lanes_w1 *L, const double *p, const double *c, const double *r) {
    for (int j = 0; j < N_PLANT; j++) L->p[j][0] = p[j];
    for (int j = 0; j < N_CTRL; j++) L->c[j][0] = c[j];
    for (int j = 0; j < N_PERT; j++) L->r[j][0] = r[j];
    L->tab[0] = c + N_CTRL;
}

/* one run, recorded every `every`-th step: rows of N_REC (x 6, z 3, u1 u2 u3, qdd 3, ZMP, L, u2 u3 commanded) */
void okr_run_trajectory(const double *x0, const double *p, const double *c, const double *r, const double *s,
                        int64_t every, double *rec, double *res) {
    Lanes_w1 L;
    lanes1(&L, p, c, r);
    run_block_w1(x0, &L, s, res, rec, every);
}

/* the kernel's noise of step `step` under perturbation r (N_PERT): out = the measured state's (6) and
 * the torques' (2), the draws of okr_run_trajectory's step `step - r[R_STEP0]` (for a sampled law, whose
 * measurement the kernel does not make) */
void okr_noise(const double *r, int64_t step, double *out) {
    Lanes_w1 L;
    static __thread Block_w1 B;
    for (int j = 0; j < N_PERT; j++) L.r[j][0] = r[j];
    draw_noise_w1(&B, &L, step - (int64_t)r[R_STEP0]);
    for (int j = 0; j < 8; j++) out[j] = B.nz[j][0];
}

/* out (n, 8) = qdd (3), saturated u2, u3, u1, ZMP, L at each row of X (n, 6) at the times T (n), the
 * integrators at zero */
void okr_eval_batch(int64_t n, const double *X, const double *T, const double *p, const double *c, double *out) {
    Lanes_w1 L;
    double r0[N_PERT] = {0};
    r0[R_LAG] = 1.0;
    lanes1(&L, p, c, r0);
    vd_w1 z[3] = {{0.0}, {0.0}, {0.0}};
    for (int64_t i = 0; i < n; i++) {
        vd_w1 x[6];
        for (int j = 0; j < 6; j++) x[j][0] = X[6 * i + j];
        Trig_w1 t = trig_w1(x);
        vd_w1 u2, u3, ext[3] = {{0.0}, {0.0}, {0.0}}, zmp, Lm;
        control_w1(x, &t, z, &L, T[i], &u2, &u3);
        Accel_w1 a = accel_w1(x, &t, L.p, u2, u3, ext);
        zmp_momentum_w1(x, &t, L.p, &a, &zmp, &Lm, 0);
        double *o = out + 8 * i;
        o[0] = a.a1[0];
        o[1] = a.a2[0];
        o[2] = a.a3[0];
        o[3] = a.u2[0];
        o[4] = a.u3[0];
        o[5] = a.u1[0];
        o[6] = zmp[0];
        o[7] = Lm[0];
    }
}

/* f(t, x) of the closed loop (integrators at zero) */
void okr_rhs(double t, const double *xin, const double *p, const double *c, double *xdot) {
    double out[8];
    okr_eval_batch(1, xin, &t, p, c, out);
    for (int j = 0; j < 3; j++) {
        xdot[j] = xin[3 + j];
        xdot[3 + j] = out[j];
    }
}

static inline void held_deriv(const double *xin, const Lanes_w1 *L, double u2, double u3, double *k,
                              double *out8) {
    vd_w1 x[6], ext[3] = {{0.0}, {0.0}, {0.0}};
    for (int j = 0; j < 6; j++) x[j][0] = xin[j];
    Trig_w1 t = trig_w1(x);
    Accel_w1 a = accel_w1(x, &t, L->p, (vd_w1){u2}, (vd_w1){u3}, ext);
    if (k) {
        for (int j = 0; j < 3; j++) k[j] = xin[3 + j];
        k[3] = a.a1[0];
        k[4] = a.a2[0];
        k[5] = a.a3[0];
    }
    if (out8) {
        vd_w1 zmp, Lm;
        zmp_momentum_w1(x, &t, L->p, &a, &zmp, &Lm, 0);
        out8[0] = a.a1[0];
        out8[1] = a.a2[0];
        out8[2] = a.a3[0];
        out8[3] = a.u2[0];
        out8[4] = a.u3[0];
        out8[5] = a.u1[0];
        out8[6] = zmp[0];
        out8[7] = Lm[0];
    }
}

/* as okr_eval_batch, each row with its own plant P[i] and actuator torques U[i] */
void okr_eval_held(int64_t n, const double *X, const double *P, const double *U, double *out) {
    Lanes_w1 L;
    for (int64_t i = 0; i < n; i++) {
        for (int j = 0; j < N_PLANT; j++) L.p[j][0] = P[N_PLANT * i + j];
        held_deriv(X + 6 * i, &L, U[2 * i], U[2 * i + 1], 0, out + 8 * i);
    }
}

/* one classical RK4 step of length h for each row, torques U (n, 2) held over the step */
void okr_step_held(int64_t n, const double *X, const double *P, const double *U, double h, double *Xn) {
    Lanes_w1 L;
    double xs[6], k1[6], k2[6], k3[6], k4[6];
    for (int64_t i = 0; i < n; i++) {
        const double *x = X + 6 * i;
        for (int j = 0; j < N_PLANT; j++) L.p[j][0] = P[N_PLANT * i + j];
        double u2 = U[2 * i], u3 = U[2 * i + 1];
        held_deriv(x, &L, u2, u3, k1, 0);
        for (int j = 0; j < 6; j++) xs[j] = x[j] + 0.5 * h * k1[j];
        held_deriv(xs, &L, u2, u3, k2, 0);
        for (int j = 0; j < 6; j++) xs[j] = x[j] + 0.5 * h * k2[j];
        held_deriv(xs, &L, u2, u3, k3, 0);
        for (int j = 0; j < 6; j++) xs[j] = x[j] + h * k3[j];
        held_deriv(xs, &L, u2, u3, k4, 0);
        for (int j = 0; j < 6; j++) Xn[6 * i + j] = x[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    }
}

/* An importable module, so that the package finds this library where the build put it; the functions
 * above are called through ctypes (kernel.py). */
static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_kernel", "The compiled closed loop (see kernel.py).",
                                    -1, NULL};

PyMODINIT_FUNC PyInit__kernel(void) { return PyModule_Create(&module); }
