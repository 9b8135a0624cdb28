/* What the FMI 2 and FMI 3 interfaces have in common (see flexarm_interface.h). */
#include <stdio.h>
#include <string.h>

#include "flexarm_interface.h"

/* the experiment: its start and stop time, and in co-simulation the importer's relative tolerance (the absolute
   one keeps flexarm's ratio to it), within solver.rtol's range: one outside it (below the floor of 1e-13, or not
   < 1: it was ignored then, without a word) is refused, said in why, and nothing is set */
int fa_if_setup(fa_model *m, int cs, int tolerance_defined, double tolerance, double start_time,
                int stop_time_defined, double stop_time, char *why, size_t why_size) {
    if (tolerance_defined && cs) {
        double value = tolerance;
        if (!(FA_RTOL_INSIDE(value))) {
            snprintf(why, why_size, "flexarm: the experiment's tolerance = %.16g is out of range: %s (the "
                     "co-simulation's solver.rtol); the experiment was not set up", tolerance, FA_RTOL_RANGE);
            return FA_IF_RANGE;
        }
        m->par[FA_PAR_ATOL] = m->par[FA_PAR_ATOL] * tolerance / m->par[FA_PAR_RTOL];
        m->par[FA_PAR_RTOL] = tolerance;
    }
    m->t = start_time;
    m->t_start = start_time;
    m->t_in = start_time;
    m->stop_defined = stop_time_defined;
    m->stop_time = stop_time;
    return FA_IF_OK;
}

int fa_if_get_reals(fa_model *m, const unsigned int vr[], size_t n, double value[]) {
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] == FA_VR_TIME) value[i] = m->t; /* FMI 3's independent variable */
        else if (fa_get_real(m, vr[i], &value[i]) < 0) return FA_IF_VR;
    }
    return FA_IF_OK;
}

int fa_if_set_reals(fa_model *m, const unsigned int vr[], size_t n, const double value[], int initializing,
                    char *why, size_t why_size) {
    size_t i;
    for (i = 0; i < n; i++) {
        int result = fa_set_real(m, vr[i], value[i], initializing || !m->ig.started);
        if (result == FA_SET_RANGE) { /* (arm.EI = -1 was taken: a beam of negative stiffness, without a word) */
            snprintf(why, why_size, "flexarm: %s = %.17g is out of range: %s; it was not set", fa_name_of(vr[i]),
                     value[i], fa_range_of(vr[i]));
            return FA_IF_RANGE;
        }
        if (result < 0) return FA_IF_VR;
    }
    return FA_IF_OK;
}

int fa_if_set_time(fa_model *m, double t) {
    m->t = t;
    m->evaluated = 0;
    return FA_IF_OK;
}

int fa_if_set_states(fa_model *m, const double x[], size_t n) {
    if (n != FA_NX) return FA_IF_SIZE;
    memcpy(m->x, x, sizeof(double) * FA_NX);
    m->evaluated = 0;
    return FA_IF_OK;
}

int fa_if_get_states(const fa_model *m, double x[], size_t n) {
    if (n != FA_NX) return FA_IF_SIZE;
    memcpy(x, m->x, sizeof(double) * FA_NX);
    return FA_IF_OK;
}

int fa_if_get_derivatives(fa_model *m, double dx[], size_t n) {
    if (n != FA_NX) return FA_IF_SIZE;
    if (fa_evaluate(m) != FA_OK) return m->code;
    memcpy(dx, m->dx, sizeof(double) * FA_NX);
    return FA_IF_OK;
}

int fa_if_get_event_indicators(fa_model *m, double z[], size_t n) {
    size_t i;
    if (n != FA_NEVENT) return FA_IF_SIZE;
    fa_evaluate(m);
    for (i = 0; i < n; i++) z[i] = m->z[i];
    return FA_IF_OK;
}

int fa_if_get_nominals(double nominal[], size_t n) {
    size_t i;
    if (n != FA_NX) return FA_IF_SIZE;
    for (i = 0; i < n; i++) nominal[i] = FA_X_NOMINAL[i];
    return FA_IF_OK;
}

/* a co-simulation step and the outputs at its end */
int fa_if_do_step(fa_model *m, double t_c, double H) {
    int code;
    if (!(H > 0)) return FA_IF_STEP;
    code = fa_do_step(m, t_c, H);
    if (code == FA_STOPPED) { /* the outputs at the crossing, where the simulation ends */
        int evaluated = fa_evaluate(m);
        return evaluated == FA_OK ? code : evaluated;
    }
    if (code != FA_OK) return code;
    return fa_evaluate(m);
}

int fa_if_event_update(fa_model *m, int *values_changed, int *next_time_defined, double *next_time,
                       int *terminate) {
    *next_time_defined = fa_event_update(m, values_changed, next_time);
    m->stop_reason = fa_stop_at(m->x);
    *terminate = m->stop_reason >= 0;
    /* the warnings of the limits passed first, also where the simulation ends here (an importer that stepped
       over the small-deflection crossing and the divergence at once is told both, as a co-simulation is) */
    fa_validity_event(m);
    if (*terminate) m->r_min_at_start = m->t <= m->t_start; /* the initial event: it started there */
    return FA_IF_OK;
}

int fa_if_validity_changed(const fa_model *m) { return fa_validity_changed(m); }

/* a warning to say at the time reached, in flexarm run's words: r passed arm.L2 (BeyondL2), |tip deflection|/r
   passed solver.max_relative_deflection (SmallDeflection); one per call, in time order */
int fa_if_take_warning(fa_model *m, char *buf, size_t size) {
    const int l2 = m->l2_pending && m->t >= m->l2_time;
    const int deflection = m->deflection_pending && m->t >= m->deflection_time;
    if (l2 && (!deflection || m->l2_time <= m->deflection_time)) {
        m->l2_pending = 0;
        snprintf(buf, size, "flexarm: protruding length r exceeded L2 = %g m at t = %.9g s (the inside part of "
                 "beam 2 would have negative length)", FA_L2, m->l2_time);
        return 1;
    }
    if (deflection) {
        m->deflection_pending = 0;
        snprintf(buf, size, "flexarm: |tip deflection|/r exceeded " FA_MAX_DEFLECTION_TEXT " at t = %.9g s (r = "
                 "%.9g m): the small-deflection beam model is no longer accurate", m->deflection_time,
                 m->deflection_r);
        return 1;
    }
    return 0;
}

int fa_if_continuous_time_mode(fa_model *m) {
    fa_continuous_time_mode(m);
    return FA_IF_OK;
}

void fa_if_message(const fa_model *m, int result, char *buf, size_t size) {
    switch (result) {
    case FA_IF_SIZE: snprintf(buf, size, "flexarm: an array of the wrong size (this FMU has %d states, %d event "
                              "indicators)", FA_NX, FA_NEVENT); break;
    case FA_IF_STEP: snprintf(buf, size, "flexarm: communication step size must be > 0"); break;
    case FA_STOPPED:
        if (m->stop_reason == FA_STOP_DIVERGED || m->stop_reason == FA_STOP_DEFLECTION) {
            /* flexarm run's words (flexarm.validity.checks: Divergence; SmallDeflection, strict) */
            double v = 0.0, w = 0.0;
            int i;
            for (i = 0; i < FA_DOF; i++) {
                v += FA_TIP_V[i] * m->x[i];
                w += FA_TIP_W[i] * m->x[i];
            }
            if (m->stop_reason == FA_STOP_DIVERGED)
                snprintf(buf, size, "flexarm: diverged: |tip deflection|/r reached " FA_DIVERGED_TEXT " at t = "
                         "%.9g s (tip V = %.4g m, W = %.4g m, r = %.9g m): the result no longer describes the arm%s",
                         m->t, v, w, m->x[0], m->r_min_at_start ? " (the simulation ends at its start)" : "");
            else
                snprintf(buf, size, "flexarm: |tip deflection|/r exceeded " FA_MAX_DEFLECTION_TEXT " at t = %.9g "
                         "s (r = %.9g m): the small-deflection beam model is no longer accurate; stopped "
                         "(solver.validity = 'strict')%s", m->t, m->x[0],
                         m->r_min_at_start ? " (the simulation ends at its start)" : "");
            break;
        }
        /* flexarm run's words for the same stop (flexarm.validity.MinimumLength) */
        if (m->r_min_at_start) {
            snprintf(buf, size, "flexarm: initial protruding length r = %.9g m " FA_R_MIN_START_TEXT
                     " (the simulation ends at its start, t = %.9g s)", m->x[0], m->t);
            break;
        }
        snprintf(buf, size, "flexarm: %s at t = %.9g s (r = %.9g m); r -> 0 is outside the beam model",
                 fa_code_message(result), m->t, m->x[0]);
        break;
    default:
        snprintf(buf, size, "flexarm: %s at t = %.9g s (r = %.9g m)", fa_code_message(result), m->t, m->x[0]);
    }
}
