/* flexarm FMU runtime: the arm's right-hand side, its outputs, the bundled controller and an embedded DOP853.
 *
 * Written once by hand (flexarm/export/fmu/c/); the model itself comes from the generated files beside it:
 * flexarm_model.h (sizes, the compiled kernel's tables of this configuration, the controller's tables, the
 * tunable parameters, the DOP853 tableau of the kernel), flexarm_kernel.c (the plant's right-hand side: the
 * compiled kernel's own code, translated to C), flexarm_equations.c (the equations of motion and the tip
 * kinematics, printed from flexarm's derivation) and flexarm_variables.c (the FMI variables).  No Python, no
 * allocation after instantiation.
 */
#ifndef FLEXARM_RUNTIME_H
#define FLEXARM_RUNTIME_H

#include <stdint.h>

#include "flexarm_model.h"

/* Right-hand-side codes: the kernel's (FA_RHS_*, flexarm.compiled._layout), and the integrator's own. */
#define FA_OK FA_RHS_OK
#define FA_STEP_TOO_SMALL 100
#define FA_START_R 101 /* at initialization: the start value of r outside (0, arm.L2] */
/* the arm reached where a flexarm run stops (m->stop_reason: r at solver.r_min, status failed; |tip deflection|/r
   at solver.diverged_relative_deflection, status diverged; at solver.max_relative_deflection with solver.validity
   = 'strict'): the FMU's simulation ends there; the state is the one at the crossing, not a failure of the
   equations */
#define FA_STOPPED 102
#define FA_STOP_R_MIN 0
#define FA_STOP_DIVERGED 1
#define FA_STOP_DEFLECTION 2

/* DOP853 with dense output, the step-size control of flexarm's compiled loop. */
typedef struct {
    double t;          /* time of y (s) */
    double h_abs;      /* the next step size to try (s); 0: SciPy's initial-step rule */
    double err_prev;   /* error norm of the last accepted step (PI control) */
    double t_old, h_step;
    double y[FA_NX], f[FA_NX], yold[FA_NX], X[FA_NX], e5[FA_NX], e3[FA_NX];
    double K[16][FA_NX];
    double F[7][FA_NX];
    int started;       /* the integration has begun (f holds F(t, y) of its current segment) */
    int restart;       /* an event at t: the next step begins a new segment there (F(t, y) to evaluate) */
    int dense_ready;   /* F holds the interpolant of the last step */
    long nfev, nsteps, nrejected;
} fa_dop853;

/* The kernel's work array of one evaluation: the regions FA_KW_* (state, derivative, q̈, M, f, the efforts u and
   sat(u), the block inputs w, the signal bus, the force elements' forces and scratch). */
typedef struct {
    double W[FA_KW_SIZE];
} fa_aux;

typedef struct {
    double par[FA_NPAR];      /* tunable and fixed parameters (flexarm_variables.c) */
    double kcf[FA_KCF_N];     /* the kernel's float configuration at the current parameters (FA_KCF0 patched) */
    double in[FA_NIN + 1];    /* input values: efforts (open loop) or setpoints (--with-controller) */
    double din[FA_NIN + 1];   /* their first time derivatives (FMI 2 co-simulation: canInterpolateInputs) */
    double t_in;              /* time at which in[] holds */
    double t;                 /* current time (s) */
    double x[FA_NX];          /* continuous state: q, qd, controller states */
    double dx[FA_NX];         /* derivative at (t, x), valid when evaluated */
    double out[FA_NOUT + 1];  /* derived outputs at (t, x) (tip, strain, acceleration, efforts) */
    double z[FA_NEVENT + 1];  /* event indicators at (t, x) */
    int evaluated;            /* dx, out, z belong to the current (t, x, inputs, parameters) */
    int code;                 /* FA_* of the last evaluation */
    int changed;              /* what the integrator integrates changed since it last ran: restart (CS) */
    int stop_defined;
    double stop_time;
    /* a sampled controller (FA_SAMPLED): its sample instants t_k = k T */
    long k_next;              /* index of the next sample instant */
    double t_sampled;         /* the last sample instant at which the controller was updated */
    int fresh;                /* no segment has started since that update (a change of inputs there redoes it) */
    int z_jumped;             /* the controller state changed at an update since the last event update (ME) */
    double z_before[FA_NZ + 1]; /* the controller state before that update */
    double rates_before[FA_NU_PLANT]; /* the axes' rates before that update (a held zero may stop them) */
    /* the elastic end stops' contacts (FA_CONTACT_EVENTS): on each stop (upper, lower), and the signs of the
       witnesses of their touch and release events at the integrator's state */
    int contact[2];
    int sign[4];
    int stopped;              /* the simulation ended where a flexarm run stops (co-simulation) */
    int stop_reason;          /* FA_STOP_*: where */
    int r_min_at_start;       /* ... or it started at or below solver.r_min (said as flexarm says it) */
    double t_start;           /* the experiment's start time (s) */
    /* r passing arm.L2 outwards (co-simulation; flexarm's run warns of it, geometry_exit): r > L2 at the
       integrator's state, and a crossing located but not yet said (its time) */
    int beyond_l2;
    int l2_pending;
    double l2_time;
    /* |tip deflection|/r passing solver.max_relative_deflection upwards (flexarm's run warns of it,
       small_deflection): at or above it at the integrator's state, and a crossing not yet said (its time, r) */
    int deflection_over;
    int deflection_pending;
    double deflection_time, deflection_r;
    fa_aux aux;
    fa_dop853 ig;
} fa_model;

void fa_init(fa_model *m);
void fa_apply_parameters(fa_model *m);
void fa_input_changed(fa_model *m);
void fa_parameter_changed(fa_model *m);
int fa_initialized(fa_model *m);
int fa_rhs(fa_model *m, double t, const double *x, double *dx, fa_aux *aux);
int fa_evaluate(fa_model *m);
int fa_do_step(fa_model *m, double t_c, double H);
int fa_event_update(fa_model *m, int *values_changed, double *next_time);
/* FA_STOP_* where the state x is where a flexarm run stops (or would not start), else -1 */
int fa_stop_at(const double *x);
/* |tip deflection|/r at the state x (1) */
double fa_relative_deflection(const double *x);
/* model exchange: whether the state crossed a validity limit the FMU has not handled (an event to enter), and
   its handling at an event (the warnings to say) */
int fa_validity_changed(const fa_model *m);
void fa_validity_event(fa_model *m);
void fa_continuous_time_mode(fa_model *m);
const char *fa_code_message(int code);

/* generated (flexarm_equations.c) */
void fa_equations(const double *q, const double *qd, const double *p, double *M, double *h, double *G);
void fa_tip(const double *q, const double *qd, const double *qdd, double *pos, double *acc);

/* generated (flexarm_kernel.c): the plant part of the kernel's right-hand side (_rhs_body after the controller) */
int64_t fa_k_plant(int64_t controller_only, double t_eval, int64_t oX, int64_t dest, double *W, const double *CF,
                   const int64_t *CI);
/* the kernel's intrinsics, for flexarm_kernel.c (flexarm_runtime.c) */
void fa_k_equations(const double *x, const double *p, double *M, double *f, const double *w);
void fa_k_elastic_force(const double *x, const double *p, double *out);

/* generated (flexarm_variables.c); fa_set_real returns FA_SET_RANGE for a parameter's value outside its range
   (the value is not set) and fa_range_of(vr) is that range as flexarm words it ("arm.EI", "must be > 0 (...)") */
#define FA_SET_RANGE (-3)
int fa_get_real(fa_model *m, unsigned int vr, double *value);
int fa_set_real(fa_model *m, unsigned int vr, double value, int initializing);
const char *fa_name_of(unsigned int vr);
const char *fa_range_of(unsigned int vr);

#endif
