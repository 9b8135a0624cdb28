/* flexarm FMU runtime (see flexarm_runtime.h).
 *
 * The right-hand side is flexarm's compiled closed loop (flexarm/compiled/_kernel_template.py): the controller
 * here (the reference PPolys and the sensors on a signal bus, w, u = D w + C z, saturation; or the held inputs of
 * a sampled controller; or the FMU's inputs), then the plant part of the kernel's own code, translated to C in
 * flexarm_kernel.c (the drives, the generated equations, the force elements, the Cholesky solve of the free
 * block, z').  A sampled controller is updated at its sample instants as flexarm.controllers.linear
 * LinearController.update does, and the integration restarts there as flexarm's does.  DOP853 is the kernel's
 * (its tableau in flexarm_model.h) with the step-size rule and the initial-step rule of the kernel's loop, so
 * that a co-simulation FMU takes the steps flexarm takes.
 */
#include <math.h>
#include <string.h>

#include "flexarm_runtime.h"

const char *fa_code_message(int code) {
    switch (code) {
    case FA_RHS_OK: return "ok";
    case FA_RHS_NONFINITE_STATE: return "the state became NaN or infinite";
    case FA_RHS_NO_BEAM: return "protruding length r <= 0: the beam model is singular there";
    case FA_RHS_NONFINITE_INPUTS: return "the efforts are not finite";
    case FA_RHS_NONFINITE_MASS: return "the mass matrix is not finite";
    case FA_RHS_NONFINITE_FORCES: return "the generalized forces are not finite";
    case FA_RHS_SINGULAR: return "the mass matrix of the free coordinates is singular (the report's S flag)";
    case FA_RHS_NONFINITE_DERIVATIVE: return "the state derivative became NaN or infinite";
    case FA_STEP_TOO_SMALL: return "required step size is less than spacing between numbers";
    case FA_START_R: return "the start value of r is out of range: " FA_START_R_TEXT;
    case FA_STOPPED: return FA_R_MIN_TEXT;
    default: return "unknown failure";
    }
}

/* the kernel's float configuration at the current parameters: FA_KCF0 with each tunable's entries set, scaled or
   shifted (FA_PATCH_*: exactly FA_KCF0 at the exported values) */
void fa_apply_parameters(fa_model *m) {
    int i;
    memcpy(m->kcf, FA_KCF0, sizeof(m->kcf));
    for (i = 0; i < FA_NPATCH; i++) {
        const int k = FA_PATCH_PAR[i], c = FA_PATCH_CF[i];
        const double v = m->par[k];
        if (FA_PATCH_KIND[i] == FA_PATCH_SET) m->kcf[c] = v;
        else if (FA_PATCH_KIND[i] == FA_PATCH_SCALE) m->kcf[c] = FA_KCF0[c] * (v / FA_PAR_START[k]);
        else m->kcf[c] = FA_KCF0[c] + (v - FA_PAR_START[k]) * FA_PATCH_SLOPE[i];
    }
}

void fa_init(fa_model *m) {
    int i;
    memset(m, 0, sizeof(*m));
    for (i = 0; i < FA_NPAR; i++) m->par[i] = FA_PAR_START[i];
    for (i = 0; i < FA_NIN; i++) m->in[i] = FA_IN_START[i];
    for (i = 0; i < FA_NX; i++) m->x[i] = FA_X_START[i];
    fa_apply_parameters(m);
    m->changed = 1;
}

static void fa_reread(fa_model *m);

/* an input was set: a sampled controller reads it at its next sample instant (or at once again at the one just
   taken); anything else integrates it from now on */
void fa_input_changed(fa_model *m) {
    m->changed |= !FA_SAMPLED;
    m->evaluated = 0;
    fa_reread(m);
}

void fa_parameter_changed(fa_model *m) {
    fa_apply_parameters(m);
    m->changed = 1;
    m->evaluated = 0;
    fa_reread(m);
}

static double fa_input(const fa_model *m, int k, double t) {
    return m->in[k] + m->din[k] * (t - m->t_in);
}

/* The leadscrews' held-zero lock (flexarm's HybridIntegration._stop_held, docs/model.md "Axis drives"): where the
   input of a moving axis whose drive can stop held (FA_HELD_STOPS: Drive.can_stop_held, the listing's self-locking
   leadscrew) is held at exactly 0 from now on (held[a]: a sampled controller's update, an effort the importer holds
   over a doStep or sets in event mode), the screw locks and takes the axis' momentum: its rate drops to 0, and it
   turns again from rest.  Axis a is coordinate a and input a.  Returns whether a rate changed. */
static int fa_stop_held(fa_model *m, const double *u, const int *held) {
    int a, stopped = 0;
    for (a = 0; a < FA_NU_PLANT; a++)
        if (FA_HELD_STOPS[a] && held[a] && u[a] == 0.0 && m->x[FA_DOF + a] != 0.0) {
            m->x[FA_DOF + a] = 0.0;
            stopped = 1;
        }
    if (stopped) m->evaluated = 0;
    return stopped;
}

#if !FA_WITH_CONTROLLER
/* the importer's efforts at t: an effort is held there when its input derivative is 0 (FMI 2 co-simulation's
   interpolated inputs pass through 0 at an instant, where nothing locks) */
static int fa_stop_held_inputs(fa_model *m, double t) {
    double u[FA_NU_PLANT];
    int held[FA_NU_PLANT], a;
    for (a = 0; a < FA_NU_PLANT; a++) {
        u[a] = fa_input(m, a, t);
        held[a] = m->din[a] == 0.0;
    }
    return fa_stop_held(m, u, held);
}
#endif

#if FA_WITH_CONTROLLER
/* the PPoly (m breakpoints x, order k, coefficients c row-major (k, m - 1)) or its derivative d at t, as
   scipy.interpolate.PPoly(t, nu=d) and the kernel evaluate it (extrapolating; find_interval then evaluate) */
static double fa_ppoly(int m, int k, const double *x, const double *c, int d, double t) {
    int interval = 0, kp, j;
    double sx, res = 0.0, z = 1.0, prefactor;
    const double xa = x[0], xb = x[m - 1];
    if (!(xa <= t && t <= xb)) {
        if (t < xa) interval = 0;
        else if (t > xb) interval = m - 2;
        else return NAN;
    } else if (t == xb) {
        interval = m - 2;
    } else {
        int low = 0, high = m - 2;
        if (t < x[1]) high = low;
        while (low < high) {
            int mid = (high + low) / 2;
            if (t < x[mid]) high = mid;
            else if (t >= x[mid + 1]) low = mid + 1;
            else { low = mid; break; }
        }
        interval = low;
    }
    sx = t - x[interval];
    for (kp = 0; kp < k; kp++) {
        if (d == 0) prefactor = 1.0;
        else if (kp < d) continue;
        else {
            prefactor = 1.0;
            for (j = kp; j > kp - d; j--) prefactor *= j;
        }
        res = res + c[(k - kp - 1) * (m - 1) + interval] * z * prefactor;
        if (kp < k - 1 && kp >= d) z *= sx;
    }
    return res;
}

/* the reference channels of the bus at t: the continuous controller's derivatives d of the position PPoly (as the
   kernel), a sampled controller's update the PPolys of the position and its derivatives (as PPolyReference);
   the setpoint inputs move the reference by their change from the configured goal */
static void fa_bus_reference(const fa_model *m, double t, double *bus, int update) {
    int a, d;
    for (d = 0; d < 3; d++)
        for (a = 0; a < FA_NREF; a++) {
            double v;
#if FA_SAMPLED
            if (update) {
                const int p = 3 * a + d;
                v = fa_ppoly(FA_UPP_M[p], FA_UPP_K[p], FA_UPP_XS + FA_UPP_XOFF[p], FA_UPP_CS + FA_UPP_COFF[p], 0, t);
            } else
#endif
                v = fa_ppoly(FA_PP_M[a], FA_PP_K[a], FA_PP_XS + FA_PP_XOFF[a], FA_PP_CS + FA_PP_COFF[a], d, t);
            if (d == 0) v += fa_input(m, a, t) - FA_GOAL[a];
            else if (d == 1) v += m->din[a];
            bus[d * FA_NREF + a] = v;
        }
    (void)update;
}

/* the sensors' channels of the bus at the state x (the kernel's sensor kinds) */
static void fa_bus_sensors(const double *x, double *bus) {
    int s, c, j;
    for (s = 0; s < FA_NSENSORS; s++) {
        const int kind = FA_SENSOR_KIND[s], bo = FA_SENSOR_BUS[s];
        const int *ip = FA_SENSOR_INTS + FA_SENSOR_IOFF[s];
        const double *fp = FA_SENSOR_FLOATS + FA_SENSOR_FOFF[s];
        for (c = 0; c < FA_SENSOR_NCH[s]; c++) {
            double v = 0.0;
            if (kind == FA_SENSOR_COORDINATE) v = x[ip[c]];
            else if (kind == FA_SENSOR_RATE) v = x[FA_DOF + ip[c]];
            else if (kind == FA_SENSOR_STRAIN) {
                const int o = ip[1 + c];
                const double r = x[ip[0]];
                double sm = 0.0;
                for (j = 0; j < ip[3]; j++) sm += fp[j] * x[o + j];
                v = sm / (r * r);
            } else if (kind == FA_SENSOR_STRAIN_RATE) {
                const int o = ip[1 + c];
                const double r = x[ip[0]], rd = x[FA_DOF + ip[0]];
                const double r2 = pow(r, 2.0), r3 = pow(r, 3.0);
                double sm = 0.0;
                for (j = 0; j < ip[3]; j++) sm += fp[j] * (x[o + FA_DOF + j] / r2 - 2.0 * x[o + j] * rd / r3);
                v = sm;
            }
            bus[bo + c] = v;
        }
    }
}

/* w_j = bus[a_j] - (bus[b_j] or the constant c_j) */
static void fa_block_inputs(const double *bus, double *w) {
    int j;
    for (j = 0; j < FA_NW; j++) {
        const double setpoint = FA_W_SP[j] >= 0 ? bus[FA_W_SP[j]] : FA_W_SPV[j];
        w[j] = bus[FA_W_IN[j]] - setpoint;
    }
}

/* sat(u) = clip(u, -u_max, u_max); NaN stays NaN */
static void fa_saturate(const double *u, double *us) {
    int a;
    for (a = 0; a < FA_NU_PLANT; a++) {
        double v = u[a];
        if (v < -FA_UMAX[a]) v = -FA_UMAX[a];
        if (v > FA_UMAX[a]) v = FA_UMAX[a];
        us[a] = v;
    }
}

/* out += M v over the nonzero entries (column, row, value) of M, in column order (LinearController's order) */
static void fa_add_product(int n, const int *col, const int *row, const double *val, const double *v, double *out) {
    int e;
    for (e = 0; e < n; e++) out[row[e]] = out[row[e]] + val[e] * v[col[e]];
}
#endif

/* the efforts at (t, x) into W: u (FA_KW_U), sat(u) (FA_KW_USAT), and the block inputs w and the bus */
static void fa_controller(const fa_model *m, double t, const double *x, double *W) {
    double *u = W + FA_KW_U, *us = W + FA_KW_USAT;
    int a;
#if FA_WITH_CONTROLLER && !FA_SAMPLED
    fa_bus_reference(m, t, W + FA_KW_BUS, 0);
    fa_bus_sensors(x, W + FA_KW_BUS);
    fa_block_inputs(W + FA_KW_BUS, W + FA_KW_WIN);
    for (a = 0; a < FA_NU_PLANT; a++) u[a] = 0.0;
    fa_add_product(FA_D_N, FA_D_COL, FA_D_ROW, FA_D_VAL, W + FA_KW_WIN, u);
    fa_add_product(FA_C_N, FA_C_COL, FA_C_ROW, FA_C_VAL, x + 2 * FA_DOF, u);
    fa_saturate(u, us);
#elif FA_WITH_CONTROLLER
    /* between the sample instants the held inputs, as the kernel's form of a sampled controller: u = 0 + 1 z_held */
    for (a = 0; a < FA_NU_PLANT; a++) u[a] = 0.0 + 1.0 * x[2 * FA_DOF + FA_NB + a];
    fa_saturate(u, us);
    (void)m;
    (void)t;
#else
    for (a = 0; a < FA_NU_PLANT; a++) u[a] = us[a] = fa_input(m, a, t);
    (void)x;
#endif
}

int fa_rhs(fa_model *m, double t, const double *x, double *dx, fa_aux *aux) {
    double *W = aux->W;
    int code;
    memcpy(W + FA_KW_X, x, sizeof(double) * FA_NX);
    fa_controller(m, t, W + FA_KW_X, W);
    code = (int)fa_k_plant(0, t, FA_KW_X, FA_KW_DX, W, m->kcf, FA_KCI);
    memcpy(dx, W + FA_KW_DX, sizeof(double) * FA_NX);
    return code;
}

/* the kernel's equation intrinsic: M, then f = h + sum_j w_j G_j over the rows of nonzero weight, ascending */
void fa_k_equations(const double *x, const double *p, double *M, double *f, const double *w) {
    double G[FA_NTERMS * FA_DOF];
    int i, j;
    fa_equations(x, x + FA_DOF, p, M, f, G);
    for (j = 0; j < FA_NTERMS; j++)
        if (w[j] != 0.0)
            for (i = 0; i < FA_DOF; i++) f[i] = f[i] + w[j] * G[j * FA_DOF + i];
}

/* the kernel's elastic-force intrinsic: the elastic row of the generalized forces at (q, qd) = x */
void fa_k_elastic_force(const double *x, const double *p, double *out) {
    double M[FA_DOF * FA_DOF], h[FA_DOF], G[FA_NTERMS * FA_DOF];
    int i;
    fa_equations(x, x + FA_DOF, p, M, h, G);
    for (i = 0; i < FA_DOF; i++) out[i] = FA_ELASTIC_ROW >= 0 ? G[FA_ELASTIC_ROW * FA_DOF + i] : NAN;
}

/* the derivative, the outputs and the event indicators at (m->t, m->x) */
/* |tip deflection|/r: hypot(V, W)/r, the tip's deflections linear in the modal coordinates (flexarm.validity
   relative_deflection) */
double fa_relative_deflection(const double *x) {
    double v = 0.0, w = 0.0;
    int i;
    for (i = 0; i < FA_DOF; i++) {
        v += FA_TIP_V[i] * x[i];
        w += FA_TIP_W[i] * x[i];
    }
    return hypot(v, w) / x[0];
}

/* the witness of |tip deflection|/r reaching limit, as flexarm's run computes it (SmallDeflection, Divergence):
   limit − |tip|/r, -1 where that is not finite; > 0 inside the limit */
static double fa_deflection_witness(const double *x, double limit) {
    const double ratio = fa_relative_deflection(x);
    return isfinite(ratio) ? limit - ratio : -1.0;
}

/* FA_STOP_* where a flexarm run stops at (or does not start from) the state x, in the order of its events
   (r_min, then small_deflection if strict, then diverged); -1 inside */
int fa_stop_at(const double *x) {
    if (!(x[0] > FA_R_MIN)) return FA_STOP_R_MIN;
    if (FA_DEFLECTION_STRICT && !(fa_deflection_witness(x, FA_MAX_DEFLECTION) > 0.0)) return FA_STOP_DEFLECTION;
    if (!(fa_deflection_witness(x, FA_DIVERGED_DEFLECTION) > 0.0)) return FA_STOP_DIVERGED;
    return -1;
}

int fa_evaluate(fa_model *m) {
    double *W = m->aux.W, *qdd = W + FA_KW_QDD;
    double pos[3], acc[3];
    int i;
    if (m->evaluated) return m->code;
    m->code = fa_rhs(m, m->t, m->x, m->dx, &m->aux);
    if (m->code != FA_OK) {
        /* the efforts are known even when the plant's checks failed; the rest is not */
        for (i = 0; i < FA_DOF; i++) qdd[i] = NAN;
    }
    fa_tip(m->x, m->x + FA_DOF, qdd, pos, acc);
    for (i = 0; i < 3; i++) {
        m->out[FA_OUT_TIP_X + i] = pos[i];
        m->out[FA_OUT_TIP_AX + i] = acc[i];
        m->out[FA_OUT_U + i] = W[FA_KW_USAT + i];
    }
    {
        double v = 0.0, w = 0.0, r = m->x[0];
        for (i = 0; i < FA_DOF; i++) {
            v += FA_TIP_V[i] * m->x[i];
            w += FA_TIP_W[i] * m->x[i];
        }
        m->out[FA_OUT_TIP_V] = v;
        m->out[FA_OUT_TIP_W] = w;
        v = 0.0;
        w = 0.0;
        for (i = 0; i < FA_NMODES; i++) {
            v += FA_STRAIN_GAIN[i] * m->x[3 + i];
            w += FA_STRAIN_GAIN[i] * m->x[3 + FA_NMODES + i];
        }
        m->out[FA_OUT_STRAIN_V] = v / (r * r);
        m->out[FA_OUT_STRAIN_W] = w / (r * r);
    }
    for (i = 0; i < FA_NEVENT; i++) {
        const int kind = FA_EVENT_KIND[i];
        if (kind == FA_EVENT_STOP_UPPER) m->z[i] = m->x[0] - FA_STOP_RMAX;
        else if (kind == FA_EVENT_STOP_LOWER) m->z[i] = FA_STOP_RMIN - m->x[0];
        else if (kind == FA_EVENT_R_MIN) m->z[i] = m->x[0] - FA_R_MIN;
        else if (kind == FA_EVENT_L2) m->z[i] = FA_L2 - m->x[0];
        else if (kind == FA_EVENT_SMALL_DEFLECTION) m->z[i] = fa_deflection_witness(m->x, FA_MAX_DEFLECTION);
        else if (kind == FA_EVENT_DIVERGED) m->z[i] = fa_deflection_witness(m->x, FA_DIVERGED_DEFLECTION);
        else m->z[i] = fabs(W[FA_KW_USAT + FA_EVENT_AXIS[i]]) - FA_LOCK[FA_EVENT_AXIS[i]]; /* FA_EVENT_LOCK */
    }
    m->evaluated = 1;
    return m->code;
}

/* ------------------------------------------------------------------------------------------ sampled controller */
#if FA_SAMPLED
/* LinearController.update at the sample instant t_k on m->x: the bus read as a digital controller reads it
   (quantized by the sensors' resolution), x_c <- A x_c + B w + K_aw (sat(u) - u) and the new sat(u) held (with
   a delay of one sample: held after the pending one) */
static void fa_update_controller(fa_model *m, double t_k) {
    double bus[FA_NCH + 1], w[FA_NW + 1], u[FA_NU_PLANT], us[FA_NU_PLANT], d[FA_NU_PLANT], xc[FA_NB + 1];
    double *z = m->x + 2 * FA_DOF;
    int i;
    fa_bus_reference(m, t_k, bus, 1);
    fa_bus_sensors(m->x, bus);
    for (i = 0; i < FA_NCH; i++)
        if (FA_RESOLUTION[i] > 0.0) bus[i] = nearbyint(bus[i] / FA_RESOLUTION[i]) * FA_RESOLUTION[i];
    fa_block_inputs(bus, w);
    for (i = 0; i < FA_NU_PLANT; i++) u[i] = 0.0;
    fa_add_product(FA_D_N, FA_D_COL, FA_D_ROW, FA_D_VAL, w, u);
    fa_add_product(FA_C_N, FA_C_COL, FA_C_ROW, FA_C_VAL, z, u);
    fa_saturate(u, us);
    for (i = 0; i < FA_NU_PLANT; i++) d[i] = us[i] - u[i];
    for (i = 0; i < FA_NB; i++) xc[i] = 0.0;
    fa_add_product(FA_A_N, FA_A_COL, FA_A_ROW, FA_A_VAL, z, xc);
    fa_add_product(FA_B_N, FA_B_COL, FA_B_ROW, FA_B_VAL, w, xc);
    fa_add_product(FA_K_N, FA_K_COL, FA_K_ROW, FA_K_VAL, d, xc);
    memcpy(m->z_before, z, sizeof(double) * FA_NZ);
    for (i = 0; i < FA_NB; i++) z[i] = xc[i];
    for (i = 0; i < FA_NU_PLANT; i++) {
        if (FA_DELAY) {
            z[FA_NB + i] = m->z_before[FA_NB + FA_NU_PLANT + i];
            z[FA_NB + FA_NU_PLANT + i] = us[i];
        } else {
            z[FA_NB + i] = us[i];
        }
    }
    m->t_sampled = t_k;
    m->fresh = 1;
    m->z_jumped = 1;
    m->evaluated = 0;
    /* the efforts held from t_k on (flexarm's _after_jump(held=True)): a moving screw axis they hold at 0 stops
       (the rates before, for an update made again at t_k: fa_reread) */
    memcpy(m->rates_before, m->x + FA_DOF, sizeof(double) * FA_NU_PLANT);
    {
        int held[FA_NU_PLANT];
        for (i = 0; i < FA_NU_PLANT; i++) held[i] = 1;
        fa_stop_held(m, z + FA_NB, held);
    }
}

/* the sample instant t_k = k T (as flexarm computes it) */
static double fa_instant(long k) { return (double)k * FA_SAMPLE_TIME; }
#endif

/* inputs or parameters set at the sample instant just taken (no step since): the controller reads them there,
   so its update is made again from the state it had before */
static void fa_reread(fa_model *m) {
#if FA_SAMPLED
    if (m->fresh) {
        memcpy(m->x + 2 * FA_DOF, m->z_before, sizeof(double) * FA_NZ);
        memcpy(m->x + FA_DOF, m->rates_before, sizeof(double) * FA_NU_PLANT);
        fa_update_controller(m, m->t_sampled);
    }
#else
    (void)m;
#endif
}

/* model exchange, the event update at m->t: a sampled controller is updated at its sample instant (the importer
   stops there at the time event reported before: t_k = k T; an instant it stepped over is taken now), and the
   next instant is reported; the controller's state jumps.  Returns whether a next event time is defined. */
int fa_event_update(fa_model *m, int *values_changed, double *next_time) {
#if FA_SAMPLED
    const double tol = 1e-12 * fmax(1.0, fabs(m->t));
    if (fa_instant(m->k_next) <= m->t + tol) {
        fa_update_controller(m, fa_instant(m->k_next));
        while (fa_instant(m->k_next) <= m->t + tol) m->k_next++;
    }
    *values_changed = m->z_jumped;
    m->z_jumped = 0;
    *next_time = fa_instant(m->k_next);
    return 1;
#else
    /* the efforts the importer set (in event mode, or before the initial event iteration) are held from now on:
       they may stop a moving screw axis (a bundled continuous controller holds none: fa_initialized) */
#if FA_WITH_CONTROLLER
    *values_changed = 0;
    (void)m;
#else
    *values_changed = fa_stop_held_inputs(m, m->t);
#endif
    *next_time = 0.0;
    return 0;
#endif
}

/* model exchange leaves event mode: what the controller read at the instant is settled (inputs set from now on
   are read at the next instant) */
void fa_continuous_time_mode(fa_model *m) {
    m->fresh = 0;
    m->z_jumped = 0;
}

/* after the initialization: the parameters in force, the first sample instant (a sampled controller is updated
   at t = k T when the run starts there, as flexarm updates it at t = 0), then the outputs */
int fa_initialized(fa_model *m) {
    fa_apply_parameters(m);
    m->evaluated = 0;
    /* (r = 100 m on a 2 m beam was refused as "the mass matrix ... is singular", r = 0 as the beam model's) */
    if (!(m->x[0] > 0.0 && m->x[0] <= FA_L2)) {
        m->code = FA_START_R;
        return m->code;
    }
    /* the sides of the validity limits the run warns at (model exchange: said at the events where they change) */
    m->beyond_l2 = 0;
    m->deflection_over = !(fa_deflection_witness(m->x, FA_MAX_DEFLECTION) > 0.0);
#if FA_WITH_CONTROLLER && !FA_SAMPLED
    {
        /* a bundled continuous controller's output that is 0 throughout on an input (no term on it:
           FA_HELD_FROM_START, its Controller.held_zeros from t = 0) locks a moving screw axis at the start */
        const double zero[FA_NU_PLANT] = {0.0, 0.0, 0.0};
        fa_stop_held(m, zero, FA_HELD_FROM_START);
    }
#endif
#if FA_SAMPLED
    {
        const double tol = 1e-12 * fmax(1.0, fabs(m->t));
        m->k_next = (long)ceil(m->t / FA_SAMPLE_TIME - 1e-9);
        if (m->k_next < 0) m->k_next = 0;
        if (fabs(fa_instant(m->k_next) - m->t) <= tol) {
            fa_update_controller(m, fa_instant(m->k_next));
            m->k_next++;
        }
    }
#endif
    return fa_evaluate(m);
}

/* ------------------------------------------------------------------------------------------ DOP853 */
/* out = sum_j a_j K[j] over the nonzero entries of a tableau row (column order, accumulated in place) */
static void fa_row_sum(const fa_dop853 *ig, const double *row, int ncols, double *out) {
    int i, j;
    for (i = 0; i < FA_NX; i++) out[i] = 0.0;
    for (j = 0; j < ncols; j++) {
        const double a = row[j];
        if (a == 0.0) continue;
        for (i = 0; i < FA_NX; i++) out[i] += ig->K[j][i] * a;
    }
}

static int fa_stage(fa_model *m, double t_base, const double *base, double h, int row, double *dest) {
    fa_dop853 *ig = &m->ig;
    int i;
    fa_row_sum(ig, FA_TAB_A[row], row, ig->X);
    for (i = 0; i < FA_NX; i++) ig->X[i] = base[i] + ig->X[i] * h;
    ig->nfev++;
    return fa_rhs(m, t_base + FA_TAB_C[row] * h, ig->X, dest, &m->aux);
}

/* F(t, y), and SciPy's initial step when h_abs <= 0 (interval: to the end of the segment) */
static int fa_ig_start(fa_model *m, double interval) {
    fa_dop853 *ig = &m->ig;
    const double rtol = m->par[FA_PAR_RTOL], atol = m->par[FA_PAR_ATOL];
    int i, code;
    ig->nfev++;
    code = fa_rhs(m, ig->t, ig->y, ig->f, &m->aux);
    if (code != FA_OK) return code;
    ig->started = 1;
    ig->dense_ready = 0;
    if (ig->h_abs <= 0.0) {
        double d0 = 0.0, d1 = 0.0, d2 = 0.0, h0, h1, v, scale;
        if (interval == 0.0) return FA_OK;
        for (i = 0; i < FA_NX; i++) {
            scale = atol + fabs(ig->y[i]) * rtol;
            v = ig->y[i] / scale;
            d0 += v * v;
            v = ig->f[i] / scale;
            d1 += v * v;
        }
        d0 = sqrt(d0 / FA_NX);
        d1 = sqrt(d1 / FA_NX);
        h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
        if (h0 > interval) h0 = interval;
        for (i = 0; i < FA_NX; i++) ig->X[i] = ig->y[i] + (ig->f[i] * 1.0) * h0;
        ig->nfev++;
        code = fa_rhs(m, ig->t + 1.0 * h0, ig->X, ig->K[1], &m->aux);
        if (code != FA_OK) return code;
        for (i = 0; i < FA_NX; i++) {
            scale = atol + fabs(ig->y[i]) * rtol;
            v = (ig->K[1][i] - ig->f[i]) / scale;
            d2 += v * v;
        }
        d2 = sqrt(d2 / FA_NX) / h0;
        if (d1 <= 1e-15 && d2 <= 1e-15) h1 = fmax(1e-6, h0 * 1e-3);
        else h1 = pow(0.01 / fmax(d1, d2), 1.0 / 8.0);
        v = 100 * h0;
        if (h1 < v) v = h1;
        if (interval < v) v = interval;
        if (FA_MAX_STEP < v) v = FA_MAX_STEP;
        ig->h_abs = v;
    }
    return FA_OK;
}

/* one accepted step, the last one clipped at t_end (a step whose stage fails is retried with a quarter of it) */
static int fa_ig_step(fa_model *m, double t_end) {
    fa_dop853 *ig = &m->ig;
    const double rtol = m->par[FA_PAR_RTOL], atol = m->par[FA_PAR_ATOL];
    const double exponent = -(1.0 / 8.0 - 0.2 * FA_BETA);
    const double min_step = 10.0 * fabs(nextafter(ig->t, INFINITY) - ig->t);
    double h_abs = ig->h_abs, h, t_new, error_norm, factor;
    int rejected = 0, retries = 0, i, row, code;
    if (h_abs > FA_MAX_STEP) h_abs = FA_MAX_STEP;
    else if (h_abs < min_step) h_abs = min_step;
    for (;;) {
        double n5 = 0.0, n3 = 0.0;
        if (h_abs < min_step) return FA_STEP_TOO_SMALL;
        h = h_abs;
        t_new = ig->t + h;
        if (t_new - t_end > 0) t_new = t_end;
        h = t_new - ig->t;
        h_abs = fabs(h);
        for (i = 0; i < FA_NX; i++) ig->K[0][i] = ig->f[i];
        code = FA_OK;
        for (row = 1; row <= 12 && code == FA_OK; row++) code = fa_stage(m, ig->t, ig->y, h, row, ig->K[row]);
        if (code != FA_OK) {
            if (retries++ >= 4) return code;
            h_abs = 0.25 * h_abs;
            rejected = 1;
            continue;
        }
        /* X is y_new (row 12 of A is B) and K[12] = F(t + h, y_new) */
        fa_row_sum(ig, FA_TAB_E5, 13, ig->e5);
        fa_row_sum(ig, FA_TAB_E3, 13, ig->e3);
        for (i = 0; i < FA_NX; i++) {
            const double sc = atol + fmax(fabs(ig->y[i]), fabs(ig->X[i])) * rtol;
            const double a5 = ig->e5[i] / sc, a3 = ig->e3[i] / sc;
            n5 += a5 * a5;
            n3 += a3 * a3;
        }
        error_norm = (n5 == 0.0 && n3 == 0.0) ? 0.0 : fabs(h) * n5 / sqrt((n5 + 0.01 * n3) * FA_NX);
        if (error_norm >= 1.0) {
            h_abs *= fmax(FA_MIN_FACTOR, FA_SAFETY * pow(error_norm, exponent));
            rejected = 1;
            ig->nrejected++;
            continue;
        }
        if (error_norm == 0.0) factor = FA_MAX_FACTOR;
        else factor = fmin(FA_MAX_FACTOR, FA_SAFETY * pow(error_norm, exponent) * pow(ig->err_prev, FA_BETA));
        if (rejected) factor = fmin(1.0, factor);
        h_abs *= factor;
        ig->err_prev = fmax(error_norm, 1e-4);
        break;
    }
    ig->t_old = ig->t;
    ig->h_step = h;
    ig->t = t_new;
    ig->h_abs = h_abs;
    for (i = 0; i < FA_NX; i++) {
        ig->yold[i] = ig->y[i];
        ig->y[i] = ig->X[i];
        ig->f[i] = ig->K[12][i];
    }
    ig->nsteps++;
    ig->dense_ready = 0;
    for (i = 0; i < FA_NX; i++)
        if (!isfinite(ig->y[i])) return FA_RHS_NONFINITE_STATE;
    return FA_OK;
}

/* the interpolant of the last accepted step: three more stages from y_old (K[12] = f_new is in place) */
static int fa_ig_dense_prepare(fa_model *m) {
    fa_dop853 *ig = &m->ig;
    const double h = ig->h_step;
    int i, row, rr, code;
    if (ig->dense_ready) return FA_OK;
    for (row = 13; row < 16; row++) {
        code = fa_stage(m, ig->t_old, ig->yold, h, row, ig->K[row]);
        if (code != FA_OK) return code;
    }
    for (i = 0; i < FA_NX; i++) {
        const double delta = ig->y[i] - ig->yold[i];
        ig->F[0][i] = delta;
        ig->F[1][i] = h * ig->K[0][i] - delta;
        ig->F[2][i] = 2.0 * delta - h * (ig->K[12][i] + ig->K[0][i]);
    }
    for (rr = 0; rr < 4; rr++) {
        fa_row_sum(ig, FA_TAB_D[rr], 16, ig->F[3 + rr]);
        for (i = 0; i < FA_NX; i++) ig->F[3 + rr][i] = h * ig->F[3 + rr][i];
    }
    ig->dense_ready = 1;
    return FA_OK;
}

static void fa_ig_dense(const fa_dop853 *ig, double t, double *out) {
    const double x = (t - ig->t_old) / ig->h_step;
    int i, k;
    for (i = 0; i < FA_NX; i++) out[i] = 0.0;
    for (k = 0; k < 7; k++) {
        const int r = 6 - k;
        for (i = 0; i < FA_NX; i++) out[i] += ig->F[r][i];
        if (k % 2 == 0) for (i = 0; i < FA_NX; i++) out[i] *= x;
        else for (i = 0; i < FA_NX; i++) out[i] *= 1.0 - x;
    }
    for (i = 0; i < FA_NX; i++) out[i] += ig->yold[i];
}

/* the state at the communication point t_target that the integrator reached or passed (its dense output) */
static int fa_ig_state_at(fa_model *m, double t_target, double tol) {
    fa_dop853 *ig = &m->ig;
    int code;
    if (ig->t > t_target + tol) {
        code = fa_ig_dense_prepare(m);
        if (code != FA_OK) return code;
        fa_ig_dense(ig, t_target, m->x);
    } else {
        memcpy(m->x, ig->y, sizeof(double) * FA_NX);
    }
    m->t = t_target;
    m->evaluated = 0;
    return FA_OK;
}

/* ------------------------------------------------------------------------------------------ stop contacts */
/* flexarm restarts its integration where r reaches an elastic end stop and where it leaves it, the instants at
   which the stop force jumps (by c δ'): the events of flexarm.elements.contact (_ElasticTouch, witness δ while
   off the stop, crossing upwards; _ElasticRelease, witness δ while on it, crossing downwards; δ = r − r_max or
   r_min − r), located on the step's dense output by Brent's method to CROSSING_XTOL (flexarm.events). */
/* The witness of r reaching solver.r_min, located as the contacts are (flexarm.validity.MinimumLength, a linear
   event r − r_min crossing downwards, on the step's dense output): event FA_WITNESS_R_MIN of fa_locate. */
#define FA_WITNESS_R_MIN 4
/* and of r passing arm.L2 (flexarm.validity.BeyondL2: a warning, the integration goes on) */
#define FA_WITNESS_L2 5
/* and of |tip deflection|/r reaching solver.max_relative_deflection (SmallDeflection: a warning, or a stop if
   strict) and solver.diverged_relative_deflection (Divergence: the stop as diverged) */
#define FA_WITNESS_SMALL_DEFLECTION 6
#define FA_WITNESS_DIVERGED 7

#if FA_CONTACT_EVENTS
static double fa_contact_witness(const fa_model *m, int event, const double *x) {
    const int side = event / 2, release = event % 2;
    const double delta = side == 0 ? x[0] - FA_STOP_RMAX : FA_STOP_RMIN - x[0];
    if (!release) return m->contact[side] ? 1.0 : delta;
    return m->contact[side] ? delta : -1.0;
}

static void fa_contact_signs(fa_model *m, const double *x) {
    int e;
    for (e = 0; e < 4; e++) m->sign[e] = fa_contact_witness(m, e, x) > 0.0;
}
#endif

/* the witness of event e (a contact's, or FA_WITNESS_R_MIN) on the last step's dense output at t */
static double fa_contact_at(fa_model *m, int e, double t) {
    double x[FA_NX];
    fa_ig_dense(&m->ig, t, x);
    if (e == FA_WITNESS_R_MIN) return x[0] - FA_R_MIN;
    if (e == FA_WITNESS_L2) return x[0] - FA_L2;
    if (e == FA_WITNESS_SMALL_DEFLECTION) return fa_deflection_witness(x, FA_MAX_DEFLECTION);
    if (e == FA_WITNESS_DIVERGED) return fa_deflection_witness(x, FA_DIVERGED_DEFLECTION);
#if FA_CONTACT_EVENTS
    return fa_contact_witness(m, e, x);
#else
    return 0.0;
#endif
}

/* Brent's method (Brent 1973, "zero"): a zero of the witness of e between a and b, to xtol = CROSSING_XTOL
   (and 4 eps relative); b when the witness does not change sign there (flexarm.integration.crossing) */
static double fa_locate(fa_model *m, int e, double a, double b) {
    const double eps = 2.220446049250313e-16;
    double fa = fa_contact_at(m, e, a), fb = fa_contact_at(m, e, b), c, fc, d, s, p, q, r, tol, mid;
    int k;
    if (fa == 0.0) return a;
    if (fb == 0.0) return b;
    if ((fa > 0.0) == (fb > 0.0)) return b;
    c = a;
    fc = fa;
    d = s = b - a;
    for (k = 0; k < 100; k++) {
        if ((fb > 0.0) == (fc > 0.0)) {
            c = a;
            fc = fa;
            d = s = b - a;
        }
        if (fabs(fc) < fabs(fb)) {
            a = b; b = c; c = a;
            fa = fb; fb = fc; fc = fa;
        }
        tol = 2.0 * eps * fabs(b) + 0.5 * FA_CROSSING_XTOL;
        mid = 0.5 * (c - b);
        if (fabs(mid) <= tol || fb == 0.0) return b;
        if (fabs(s) < tol || fabs(fa) <= fabs(fb)) {
            d = s = mid; /* bisection */
        } else {
            double ratio = fb / fa;
            if (a == c) { /* secant */
                p = 2.0 * mid * ratio;
                q = 1.0 - ratio;
            } else { /* inverse quadratic interpolation */
                q = fa / fc;
                r = fb / fc;
                p = ratio * (2.0 * mid * q * (q - r) - (b - a) * (r - 1.0));
                q = (q - 1.0) * (r - 1.0) * (ratio - 1.0);
            }
            if (p > 0.0) q = -q;
            else p = -p;
            if (2.0 * p < 3.0 * mid * q - fabs(tol * q) && p < fabs(0.5 * s * q)) {
                s = d;
                d = p / q;
            } else {
                d = s = mid;
            }
        }
        a = b;
        fa = fb;
        b += fabs(d) > tol ? d : (mid > 0.0 ? tol : -tol);
        fb = fa_contact_at(m, e, b);
    }
    return b;
}

#if FA_CONTACT_EVENTS
/* after an accepted step: the contact events in it; at the first, the contacts switch and the integration
   restarts there (the step's dense output stays valid up to it) */
static int fa_contacts(fa_model *m) {
    fa_dop853 *ig = &m->ig;
    double when[4], first = INFINITY;
    int e, found = 0, code;
    for (e = 0; e < 4; e++) {
        const int now = fa_contact_witness(m, e, ig->y) > 0.0;
        when[e] = INFINITY;
        if (now != m->sign[e] && (e % 2 == 0 ? now : !now)) found = 1, when[e] = -1.0;
    }
    if (!found) {
        fa_contact_signs(m, ig->y);
        return FA_OK;
    }
    code = fa_ig_dense_prepare(m);
    if (code != FA_OK) return code;
    for (e = 0; e < 4; e++)
        if (when[e] < 0.0) {
            when[e] = fa_locate(m, e, ig->t_old, ig->t);
            if (when[e] < first) first = when[e];
        }
    for (e = 0; e < 4; e++)
        if (when[e] <= first + FA_SIMULTANEOUS_TOL) m->contact[e / 2] = e % 2 == 0;
    fa_ig_dense(ig, first, ig->y);
    ig->t = first;
    ig->restart = 1;
    fa_contact_signs(m, ig->y);
    return FA_OK;
}
#endif

/* after an accepted step: the validity events of flexarm's run in it, located on the step's dense output by
   Brent's method to CROSSING_XTOL as the run locates them (flexarm.validity.checks; the steps are not changed).
   Where one stops the run (r at solver.r_min, |tip deflection|/r at solver.diverged_relative_deflection, or at
   solver.max_relative_deflection if strict; the first in time, simultaneous ones in the run's order) the
   integration stops at the crossing, whose state is the FMU's from now on (the getters read it), and the
   simulation ends there.  The warnings before it (r passing arm.L2 outwards; |tip|/r passing
   solver.max_relative_deflection upwards) are left to be said when the communication point reaches them (the
   last crossing of each, if several passed since the importer last heard). */
static int fa_step_events(fa_model *m) {
    fa_dop853 *ig = &m->ig;
    const double *y = ig->y;
    const int beyond = y[0] > FA_L2;
    const int over = !(fa_deflection_witness(y, FA_MAX_DEFLECTION) > 0.0);
    /* the stops in the run's order (FA_STOP_*), with their witnesses */
    const int stop_witness[3] = {FA_WITNESS_R_MIN, FA_WITNESS_DIVERGED, FA_WITNESS_SMALL_DEFLECTION};
    const int order[3] = {FA_STOP_R_MIN, FA_STOP_DEFLECTION, FA_STOP_DIVERGED};
    int crossed[3], k, code, reason = -1;
    double when[3], first = INFINITY;
    crossed[FA_STOP_R_MIN] = !(y[0] > FA_R_MIN);
    crossed[FA_STOP_DIVERGED] = !(fa_deflection_witness(y, FA_DIVERGED_DEFLECTION) > 0.0);
    crossed[FA_STOP_DEFLECTION] = FA_DEFLECTION_STRICT && over && !m->deflection_over;
    if (!crossed[0] && !crossed[1] && !crossed[2] && !(beyond && !m->beyond_l2) && !(over && !m->deflection_over)) {
        m->beyond_l2 = beyond;
        m->deflection_over = over;
        return FA_OK;
    }
    code = fa_ig_dense_prepare(m);
    if (code != FA_OK) return code;
    for (k = 0; k < 3; k++) {
        when[k] = crossed[k] ? fa_locate(m, stop_witness[k], ig->t_old, ig->t) : INFINITY;
        if (when[k] < first) first = when[k];
    }
    for (k = 0; k < 3 && reason < 0; k++)
        if (crossed[order[k]] && when[order[k]] <= first + FA_SIMULTANEOUS_TOL) reason = order[k];
    if (beyond && !m->beyond_l2) {
        const double t_cross = fa_locate(m, FA_WITNESS_L2, ig->t_old, ig->t);
        if (reason < 0 || t_cross <= when[reason]) {
            m->l2_time = t_cross;
            m->l2_pending = 1;
        }
    }
    if (over && !m->deflection_over && !FA_DEFLECTION_STRICT) {
        const double t_cross = fa_locate(m, FA_WITNESS_SMALL_DEFLECTION, ig->t_old, ig->t);
        if (reason < 0 || t_cross <= when[reason]) {
            double x[FA_NX];
            fa_ig_dense(ig, t_cross, x);
            m->deflection_time = t_cross;
            m->deflection_r = x[0];
            m->deflection_pending = 1;
        }
    }
    m->beyond_l2 = beyond;
    m->deflection_over = over;
    if (reason < 0) return FA_OK;
    fa_ig_dense(ig, when[reason], ig->y);
    ig->t = when[reason];
    memcpy(m->x, ig->y, sizeof(double) * FA_NX);
    m->t = when[reason];
    m->evaluated = 0;
    m->stopped = 1;
    m->stop_reason = reason;
    return FA_STOPPED;
}

/* r beyond arm.L2 in its event indicator's own domain (arm.L2 - r not > 0): an importer that locates the
   crossing hands back the state with r = L2 exactly, where r > L2 was false (the warning came a step late in
   FMI 2, and never in FMI 3, which does not call CompletedIntegratorStep) */
static int fa_beyond_l2(const double *x) { return !(FA_L2 - x[0] > 0.0); }

/* model exchange: the state crossed a validity limit since the last event (the importer stepped past its event
   indicator's zero without locating it, or is on it): an event to enter */
int fa_validity_changed(const fa_model *m) {
    return fa_stop_at(m->x) >= 0 || fa_beyond_l2(m->x) != m->beyond_l2
           || (!(fa_deflection_witness(m->x, FA_MAX_DEFLECTION) > 0.0)) != m->deflection_over;
}

/* model exchange, at an event: the warnings of the limits passed since the last (r beyond arm.L2, at its event
   indicator arm.L2 − r; |tip deflection|/r beyond solver.max_relative_deflection), said by the importer's logger
   at the event's time, as flexarm's run warns at its located crossing */
void fa_validity_event(fa_model *m) {
    const int beyond = fa_beyond_l2(m->x);
    const int over = !(fa_deflection_witness(m->x, FA_MAX_DEFLECTION) > 0.0);
    if (beyond && !m->beyond_l2) {
        m->l2_time = m->t;
        m->l2_pending = 1;
    }
    if (over && !m->deflection_over && !FA_DEFLECTION_STRICT) {
        m->deflection_time = m->t;
        m->deflection_r = m->x[0];
        m->deflection_pending = 1;
    }
    m->beyond_l2 = beyond;
    m->deflection_over = over;
}

/* one accepted step towards t_end, beginning a new segment first if an event asked for one (flexarm's first
   step after a restart: the step size reached, capped at the segment) */
static int fa_ig_advance(fa_model *m, double t_end) {
    fa_dop853 *ig = &m->ig;
    int code;
    if (ig->restart) {
        if (ig->h_abs > t_end - ig->t) ig->h_abs = t_end - ig->t;
        ig->err_prev = 1e-4;
        ig->restart = 0;
        code = fa_ig_start(m, fabs(t_end - ig->t));
        if (code != FA_OK) return code;
    }
    code = fa_ig_step(m, t_end);
#if FA_CONTACT_EVENTS
    if (code == FA_OK) code = fa_contacts(m);
#endif
    /* (after the contacts: a contact earlier in the step changes what follows it, and the step ends there) */
    if (code == FA_OK) code = fa_step_events(m);
    return code;
}

/* (re)start the integration at (t, m->x) towards t_bound: F(t, y) and the first step, which is the step size the
   integrator had reached capped at the segment (flexarm's first_step_of_segment), solver.first_step at the very
   start, or SciPy's initial-step rule */
static int fa_ig_restart(fa_model *m, double t, double t_bound, double cap) {
    fa_dop853 *ig = &m->ig;
    double first = ig->started ? ig->h_abs : FA_FIRST_STEP;
    if (first > cap) first = cap;
    ig->t = t;
    memcpy(ig->y, m->x, sizeof(ig->y));
    ig->h_abs = first > 0.0 ? first : 0.0;
    ig->err_prev = 1e-4;
    ig->restart = 0;
    m->beyond_l2 = ig->y[0] > FA_L2; /* (a state the importer set beyond L2 was refused or said before) */
    m->deflection_over = !(fa_deflection_witness(ig->y, FA_MAX_DEFLECTION) > 0.0);
#if FA_CONTACT_EVENTS
    if (!ig->started) /* flexarm's initialize at the start: on a stop if r is beyond it */
        for (int side = 0; side < 2; side++)
            m->contact[side] = (side == 0 ? ig->y[0] - FA_STOP_RMAX : FA_STOP_RMIN - ig->y[0]) > 0.0;
    fa_contact_signs(m, ig->y);
#endif
    return fa_ig_start(m, fabs(t_bound - t));
}

/* Co-simulation step from the communication point t_c to t_c + H.  While inputs and parameters stay as they
   are, the integrator keeps its own steps across communication points (the state at a point is its dense
   output), so the FMU takes the steps of one flexarm run; after a change it restarts at t_c (from the dense
   output if it had stepped past it) with the step size it had reached, as flexarm does at a sample instant.
   A sampled controller is updated at its sample instants t_k = k T inside the step: the integration stops at
   t_k (its last step clipped there), the controller reads the state and the inputs there, and a new segment
   starts from t_k, as flexarm's integration restarts at each sample instant.  An instant that ends the step is
   taken at its end (the outputs show the new held inputs); inputs set there before the next step are read by
   that update again (fa_reread). */
int fa_do_step(fa_model *m, double t_c, double H) {
    fa_dop853 *ig = &m->ig;
    const double t_target = t_c + H;
    const double tol = 1e-12 * fmax(1.0, fabs(t_target));
    const double t_clip = m->stop_defined ? m->stop_time : INFINITY;
    int code;
    /* the simulation ended where a flexarm run stops (r at solver.r_min, diverged); started there (or set
       there), it ends at once, as a flexarm run started there stops at t = 0 */
    if (m->stopped) return FA_STOPPED;
    if (fa_stop_at(m->x) >= 0) {
        m->stop_reason = fa_stop_at(m->x);
        m->r_min_at_start = !ig->started;
        m->t = t_c;
        m->evaluated = 0;
        m->stopped = 1;
        return FA_STOPPED;
    }
#if FA_SAMPLED
    int restart = m->changed;
    m->changed = 0;
    for (;;) {
        const double t_k = fa_instant(m->k_next);
        const int at_instant = t_k < t_clip * (1 - 1e-15);
        const double t_bound = at_instant ? t_k : t_clip;
        if (m->fresh || !ig->started || restart) {
            /* a new segment from the sample instant (or, after a parameter changed between two, from t_c) */
            const double t0 = m->fresh ? m->t_sampled : t_c;
            code = fa_ig_restart(m, t0, t_bound, m->fresh ? t_bound - t0 : H);
            if (code != FA_OK) return code;
            m->fresh = restart = 0;
        }
        while (ig->t < t_bound && ig->t < t_target - tol) {
            code = fa_ig_advance(m, t_bound);
            if (code != FA_OK) return code;
        }
        if (at_instant && ig->t >= t_bound && t_bound <= t_target + tol) { /* the instant is in this step */
            memcpy(m->x, ig->y, sizeof(double) * FA_NX);
            fa_update_controller(m, t_bound);
            m->k_next++;
            if (t_bound >= t_target - tol) {
                m->t = t_target;
                m->evaluated = 0;
                return FA_OK;
            }
            continue;
        }
        return fa_ig_state_at(m, t_target, tol);
    }
#else
    if (!ig->started || m->changed) {
        /* m->x is the state at t_c: the dense output of the step that passed it, or the importer's; the efforts
           held from t_c on stop a moving screw axis they hold at 0, as flexarm's stepped arm at a step's start */
#if !FA_WITH_CONTROLLER
        fa_stop_held_inputs(m, t_c);
#endif
        code = fa_ig_restart(m, t_c, t_clip, ig->started ? H : INFINITY);
        if (code != FA_OK) return code;
    }
    m->changed = 0;
    while (ig->t < t_target - tol) {
        code = fa_ig_advance(m, t_clip);
        if (code != FA_OK) return code;
    }
    return fa_ig_state_at(m, t_target, tol);
#endif
}
