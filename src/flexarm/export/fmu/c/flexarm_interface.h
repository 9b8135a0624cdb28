/* What the FMI 2 and FMI 3 interfaces of a flexarm FMU have in common (flexarm_interface.c): the experiment's
 * setup, the variables, model exchange's states and derivatives, co-simulation's step and the messages of a
 * failure.  The wrappers (fmi2_wrapper.c, fmi3_wrapper.c) only translate the standard's types and statuses.
 */
#ifndef FLEXARM_INTERFACE_H
#define FLEXARM_INTERFACE_H

#include <stddef.h>

#include "flexarm_runtime.h"

/* Results of the interface functions besides a right-hand-side code (FA_RHS_*, FA_STEP_TOO_SMALL, > 0). */
#define FA_IF_OK 0
#define FA_IF_SIZE (-1)        /* an array of the wrong size */
#define FA_IF_VR (-2)          /* a value reference the FMU does not have, or a variable that cannot be set now */
#define FA_IF_STEP (-3)        /* a communication step size <= 0 */
#define FA_IF_RANGE (-4)       /* a parameter's value outside its range (not set; fa_if_set_reals says which) */

/* FA_IF_RANGE: a co-simulation's tolerance outside solver.rtol's range, said in why (why_size bytes); nothing set */
int fa_if_setup(fa_model *m, int cs, int tolerance_defined, double tolerance, double start_time,
                int stop_time_defined, double stop_time, char *why, size_t why_size);
int fa_if_get_reals(fa_model *m, const unsigned int vr[], size_t n, double value[]);
/* FA_IF_RANGE: the first value outside its parameter's range, said in why (why_size bytes); those before it are
   set, it and those after it are not */
int fa_if_set_reals(fa_model *m, const unsigned int vr[], size_t n, const double value[], int initializing,
                    char *why, size_t why_size);
int fa_if_set_time(fa_model *m, double t);
int fa_if_set_states(fa_model *m, const double x[], size_t n);
int fa_if_get_states(const fa_model *m, double x[], size_t n);
int fa_if_get_derivatives(fa_model *m, double dx[], size_t n);
int fa_if_get_event_indicators(fa_model *m, double z[], size_t n);
int fa_if_get_nominals(double nominal[], size_t n);
/* FA_STOPPED: the step ended early where a flexarm run stops (r at solver.r_min, diverged; m->t, the state and
   outputs there) */
int fa_if_do_step(fa_model *m, double t_c, double H);
/* model exchange's events: the update at the current time (whether the states changed, the next time event,
   whether the simulation ends: r at or below solver.r_min, |tip deflection|/r at its divergence limit, where a
   flexarm run stops; the warnings of the limits passed left to fa_if_take_warning) */
int fa_if_event_update(fa_model *m, int *values_changed, int *next_time_defined, double *next_time,
                       int *terminate);
/* a validity limit crossed since the last event (model exchange: the importer is asked to enter event mode, where
   the simulation terminates or the warning is said) */
int fa_if_validity_changed(const fa_model *m);
/* 1 and the text of a warning in buf where the time reached passed one (r exceeded arm.L2, |tip deflection|/r
   exceeded solver.max_relative_deflection), else 0 */
int fa_if_take_warning(fa_model *m, char *buf, size_t size);
int fa_if_continuous_time_mode(fa_model *m);
/* the text of a failure (result < 0 or a right-hand-side code) into buf */
void fa_if_message(const fa_model *m, int result, char *buf, size_t size);

#endif
