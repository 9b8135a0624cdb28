/* FMI 2.0 interface of the flexarm FMU (model exchange and co-simulation in one library). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "flexarm_interface.h"

typedef struct {
    fa_model m;
    fmi2CallbackFunctions cb;
    /* the instance name, copied: the importer's string need not outlive fmi2Instantiate (FMPy passes a
       temporary), and the logger reads it whenever the FMU logs */
    char name[128];
    fmi2Type type;
    int logging;
    int initializing;
    int terminated;
} fa_instance;

static void fa_log(fa_instance *s, fmi2Status status, const char *category, const char *message) {
    if (s->cb.logger && (s->logging || status > fmi2Warning))
        s->cb.logger(s->cb.componentEnvironment, s->name, status, category, "%s", message);
}

static fmi2Status fa_failed(fa_instance *s, int result) {
    char text[256];
    fa_if_message(&s->m, result, text, sizeof(text));
    fa_log(s, fmi2Error, "logStatusError", text);
    return fmi2Error;
}

/* the warnings of the limits passed (r beyond arm.L2, |tip deflection|/r beyond solver.max_relative_deflection),
   said with debug logging on: logging while a run goes on is what an importer asks for by it (FMPy 0.3's default
   logger proxy holds one global callback, which a simulate_fmu(logger=...) before leaves dangling: a warning the
   base run gives in every simulation crashed such a process).  Whether one was said. */
static int fa_said_warnings(fa_instance *s) {
    char text[256];
    int said = 0;
    while (fa_if_take_warning(&s->m, text, sizeof(text)))
        if (s->logging && s->cb.logger) {
            s->cb.logger(s->cb.componentEnvironment, s->name, fmi2Warning, "logStatusWarning", "%s", text);
            said = 1;
        }
    return said;
}

/* the arm reached where a flexarm run stops (r at solver.r_min, diverged): said whatever the debug logging, since
   it ends the simulation (with status: fmi2Discard from a co-simulation step, fmi2Warning at a model-exchange
   event) */
static void fa_said_stop(fa_instance *s, fmi2Status status) {
    char text[320];
    fa_said_warnings(s);
    fa_if_message(&s->m, FA_STOPPED, text, sizeof(text));
    if (s->cb.logger)
        s->cb.logger(s->cb.componentEnvironment, s->name, status,
                     status == fmi2Discard ? "logStatusDiscard" : "logStatusWarning", "%s", text);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    ((fa_instance *)c)->logging = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    fa_instance *s;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions) return NULL;
    if (!fmuGUID || strcmp(fmuGUID, FA_GUID) != 0) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              "flexarm: wrong GUID %s (this FMU is %s)", fmuGUID ? fmuGUID : "(null)", FA_GUID);
        return NULL;
    }
    if ((fmuType == fmi2ModelExchange && !FA_HAS_ME) || (fmuType == fmi2CoSimulation && !FA_HAS_CS)) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              "flexarm: this FMU was exported without this interface type");
        return NULL;
    }
    s = (fa_instance *)calloc(1, sizeof(fa_instance));
    if (!s) return NULL;
    s->cb = *functions;
    snprintf(s->name, sizeof(s->name), "%s", instanceName ? instanceName : "flexarm");
    s->type = fmuType;
    s->logging = loggingOn;
    fa_init(&s->m);
    return s;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    fa_instance *s = (fa_instance *)c;
    char why[512];
    if (fa_if_setup(&s->m, s->type == fmi2CoSimulation, toleranceDefined, tolerance, startTime, stopTimeDefined,
                    stopTime, why, sizeof(why)) != FA_IF_OK) {
        fa_log(s, fmi2Error, "logStatusError", why);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ((fa_instance *)c)->initializing = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    fa_instance *s = (fa_instance *)c;
    s->initializing = 0;
    if (fa_initialized(&s->m) != FA_OK) return fa_failed(s, s->m.code);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    ((fa_instance *)c)->terminated = 1;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    fa_instance *s = (fa_instance *)c;
    fa_init(&s->m);
    s->initializing = 0;
    s->terminated = 0;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    fa_instance *s = (fa_instance *)c;
    if (fa_if_get_reals(&s->m, vr, nvr, value) == FA_IF_OK) return fmi2OK;
    fa_log(s, fmi2Error, "logStatusError", "flexarm: unknown value reference");
    return fmi2Error;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    fa_instance *s = (fa_instance *)c;
    char why[512];
    int result = fa_if_set_reals(&s->m, vr, nvr, value, s->initializing, why, sizeof(why));
    if (result == FA_IF_OK) return fmi2OK;
    fa_log(s, fmi2Error, "logStatusError", result == FA_IF_RANGE ? why : "flexarm: this variable cannot be set now");
    return fmi2Error;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    (void)c; (void)vr; (void)value;
    return nvr == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    (void)c; (void)vr; (void)value;
    return nvr == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)c; (void)vr; (void)value;
    return nvr == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    (void)c; (void)vr; (void)value;
    return nvr == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    (void)c; (void)vr; (void)value;
    return nvr == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)c; (void)vr; (void)value;
    return nvr == 0 ? fmi2OK : fmi2Error;
}

/* FMU state and directional derivatives: not provided (canGetAndSetFMUstate, providesDirectionalDerivative false) */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) { (void)c; (void)state; return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) { (void)c; (void)state; return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) { (void)c; (void)state; return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)c; (void)state; (void)size;
    return fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    (void)c; (void)state; (void)bytes; (void)size;
    return fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    (void)c; (void)bytes; (void)size; (void)state;
    return fmi2Error;
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[], size_t nUnknown,
                                        const fmi2ValueReference vKnown[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)c; (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return fmi2Error;
}

/* ------------------------------------------------------------------------------------------ model exchange */
fmi2Status fmi2EnterEventMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    fa_instance *s = (fa_instance *)c;
    int changed, defined, terminate;
    double next;
    fa_if_event_update(&s->m, &changed, &defined, &next, &terminate);
    info->newDiscreteStatesNeeded = fmi2False;
    /* r at solver.r_min, |tip deflection|/r at its divergence limit (their event indicators reached 0): the
       simulation ends there, as flexarm's run */
    info->terminateSimulation = terminate ? fmi2True : fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = changed ? fmi2True : fmi2False;
    info->nextEventTimeDefined = defined ? fmi2True : fmi2False;
    info->nextEventTime = next;
    if (terminate) {
        fa_said_stop(s, fmi2Warning);
        return fmi2Warning;
    }
    return fa_said_warnings(s) ? fmi2Warning : fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    fa_if_continuous_time_mode(&((fa_instance *)c)->m);
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    /* an importer that stepped past a validity event indicator's zero without locating it: the event there */
    *enterEventMode = fa_if_validity_changed(&((fa_instance *)c)->m) ? fmi2True : fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

/* an interface result as a status: errors of the model are logged, a wrong array size is not */
static fmi2Status fa_status(fa_instance *s, int result) {
    if (result == FA_IF_OK) return fmi2OK;
    if (result == FA_IF_SIZE) return fmi2Error;
    return fa_failed(s, result);
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    return fa_status((fa_instance *)c, fa_if_set_time(&((fa_instance *)c)->m, time));
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    return fa_status((fa_instance *)c, fa_if_set_states(&((fa_instance *)c)->m, x, nx));
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    return fa_status((fa_instance *)c, fa_if_get_derivatives(&((fa_instance *)c)->m, derivatives, nx));
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    return fa_status((fa_instance *)c, fa_if_get_event_indicators(&((fa_instance *)c)->m, eventIndicators, ni));
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    return fa_status((fa_instance *)c, fa_if_get_states(&((fa_instance *)c)->m, x, nx));
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    return fa_status((fa_instance *)c, fa_if_get_nominals(x_nominal, nx));
}

/* ------------------------------------------------------------------------------------------ co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    fa_instance *s = (fa_instance *)c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        int k = (int)vr[i] - FA_VR_INPUT0;
        if (k < 0 || k >= FA_NIN || order[i] != 1) {
            fa_log(s, fmi2Error, "logStatusError", "flexarm: input derivatives of order 1 of the inputs only");
            return fmi2Error;
        }
        if (s->m.din[k] != value[i]) {
            s->m.din[k] = value[i];
            s->m.t_in = s->m.t;
            fa_input_changed(&s->m);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)c; (void)vr; (void)order; (void)value;
    return nvr == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    fa_instance *s = (fa_instance *)c;
    int result;
    (void)noSetFMUStatePriorToCurrentPoint;
    result = fa_if_do_step(&s->m, currentCommunicationPoint, communicationStepSize);
    if (result == FA_STOPPED) {
        /* the arm left the beam model's domain (r at solver.r_min, |tip deflection|/r at its divergence limit,
           where flexarm's run stops): the step was computed up to the crossing (fmi2LastSuccessfulTime), the state
           there is valid, and the slave asks to terminate (fmi2Terminated) -- FMI 2's fmi2Discard, not fmi2Error,
           which would leave no valid state */
        fa_said_stop(s, fmi2Discard);
        return fmi2Discard;
    }
    if (result == FA_IF_OK && fa_said_warnings(s)) return fmi2Warning;
    return fa_status(s, result);
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Status *value) {
    (void)c; (void)kind; *value = fmi2OK;
    return fmi2OK;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Real *value) {
    fa_instance *s = (fa_instance *)c;
    if (kind != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = s->m.t;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Integer *value) {
    (void)c; (void)kind; (void)value;
    return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Boolean *value) {
    *value = fmi2False;
    if (kind != fmi2Terminated) return fmi2Discard;
    *value = ((fa_instance *)c)->m.stopped ? fmi2True : fmi2False; /* where a flexarm run stops */
    return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind kind, fmi2String *value) {
    (void)c; (void)kind; (void)value;
    return fmi2Discard;
}
