/* FMI 3.0 interface of the flexarm FMU (model exchange and co-simulation in one library). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "flexarm_interface.h"

typedef struct {
    fa_model m;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    char name[128];
    int cs;
    int early_return; /* the importer allows fmi3DoStep to return early (earlyReturnAllowed) */
    int logging;
    int initializing;
} fa_instance;

static void fa_log(fa_instance *s, fmi3Status status, const char *message) {
    if (s->log && (s->logging || status > fmi3Warning)) s->log(s->env, status, "logStatusError", message);
}

/* the warnings of the limits passed (r beyond arm.L2, |tip deflection|/r beyond solver.max_relative_deflection),
   said with debug logging on, as FMI 2's.  Whether one was said. */
static int fa_said_warnings(fa_instance *s) {
    char text[256];
    int said = 0;
    while (fa_if_take_warning(&s->m, text, sizeof(text)))
        if (s->logging && s->log) {
            s->log(s->env, fmi3Warning, "logStatusWarning", text);
            said = 1;
        }
    return said;
}

/* the arm reached where a flexarm run stops (r at solver.r_min, diverged): said whatever the debug logging, since
   it ends the simulation */
static void fa_said_stop(fa_instance *s) {
    char text[320];
    fa_said_warnings(s);
    fa_if_message(&s->m, FA_STOPPED, text, sizeof(text));
    if (s->log) s->log(s->env, fmi3Warning, "logStatusWarning", text);
}

static fmi3Status fa_failed(fa_instance *s, int result) {
    char text[256];
    fa_if_message(&s->m, result, text, sizeof(text));
    fa_log(s, fmi3Error, text);
    return fmi3Error;
}

/* an interface result as a status: errors of the model are logged, a wrong array size is not */
static fmi3Status fa_status(fa_instance *s, int result) {
    if (result == FA_IF_OK) return fmi3OK;
    if (result == FA_IF_SIZE) return fmi3Error;
    return fa_failed(s, result);
}

static fa_instance *fa_new(fmi3String name, fmi3String token, fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                           fmi3LogMessageCallback log, int cs) {
    fa_instance *s;
    if (!token || strcmp(token, FA_GUID) != 0) {
        if (log) log(env, fmi3Error, "logStatusError", "flexarm: wrong instantiation token");
        return NULL;
    }
    if ((cs && !FA_HAS_CS) || (!cs && !FA_HAS_ME)) {
        if (log) log(env, fmi3Error, "logStatusError", "flexarm: this FMU was exported without this interface type");
        return NULL;
    }
    s = (fa_instance *)calloc(1, sizeof(fa_instance));
    if (!s) return NULL;
    s->env = env;
    s->log = log;
    snprintf(s->name, sizeof(s->name), "%s", name ? name : "flexarm");
    s->cs = cs;
    s->logging = loggingOn;
    fa_init(&s->m);
    return s;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    (void)nCategories;
    (void)categories;
    ((fa_instance *)instance)->logging = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath;
    (void)visible;
    return fa_new(instanceName, instantiationToken, loggingOn, instanceEnvironment, logMessage, 0);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath; (void)visible; (void)eventModeUsed;
    fa_instance *s;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    s = fa_new(instanceName, instantiationToken, loggingOn, instanceEnvironment, logMessage, 1);
    if (s) s->early_return = earlyReturnAllowed;
    return s;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "flexarm: no scheduled execution");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    fa_instance *s = (fa_instance *)instance;
    char why[512];
    if (fa_if_setup(&s->m, s->cs, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime, why,
                    sizeof(why)) != FA_IF_OK) {
        fa_log(s, fmi3Error, why);
        return fmi3Error;
    }
    s->initializing = 1;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    fa_instance *s = (fa_instance *)instance;
    s->initializing = 0;
    if (fa_initialized(&s->m) != FA_OK) return fa_failed(s, s->m.code);
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { (void)instance; return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance instance) { (void)instance; return fmi3OK; }

fmi3Status fmi3Reset(fmi3Instance instance) {
    fa_instance *s = (fa_instance *)instance;
    fa_init(&s->m);
    s->initializing = 0;
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
    fa_instance *s = (fa_instance *)instance;
    if (nValues != nValueReferences) return fmi3Error;
    if (fa_if_get_reals(&s->m, valueReferences, nValueReferences, values) == FA_IF_OK) return fmi3OK;
    fa_log(s, fmi3Error, "flexarm: unknown value reference");
    return fmi3Error;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues) {
    fa_instance *s = (fa_instance *)instance;
    if (nValues != nValueReferences) return fmi3Error;
    char why[512];
    int result = fa_if_set_reals(&s->m, valueReferences, nValueReferences, values, s->initializing, why, sizeof(why));
    if (result == FA_IF_OK) return fmi3OK;
    fa_log(s, fmi3Error, result == FA_IF_RANGE ? why : "flexarm: this variable cannot be set now");
    return fmi3Error;
}

/* The FMU has Float64 variables only: the other types have nothing to get or set. */
#define FA_NO_VARIABLES(name, type)                                                                         \
    fmi3Status name(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, \
                    type values[], size_t nValues) {                                                        \
        (void)instance; (void)valueReferences; (void)values; (void)nValues;                                 \
        return nValueReferences == 0 ? fmi3OK : fmi3Error;                                                 \
    }
FA_NO_VARIABLES(fmi3GetFloat32, fmi3Float32)
FA_NO_VARIABLES(fmi3GetInt8, fmi3Int8)
FA_NO_VARIABLES(fmi3GetUInt8, fmi3UInt8)
FA_NO_VARIABLES(fmi3GetInt16, fmi3Int16)
FA_NO_VARIABLES(fmi3GetUInt16, fmi3UInt16)
FA_NO_VARIABLES(fmi3GetInt32, fmi3Int32)
FA_NO_VARIABLES(fmi3GetUInt32, fmi3UInt32)
FA_NO_VARIABLES(fmi3GetInt64, fmi3Int64)
FA_NO_VARIABLES(fmi3GetUInt64, fmi3UInt64)
FA_NO_VARIABLES(fmi3GetBoolean, fmi3Boolean)
FA_NO_VARIABLES(fmi3GetString, fmi3String)
FA_NO_VARIABLES(fmi3SetFloat32, const fmi3Float32)
FA_NO_VARIABLES(fmi3SetInt8, const fmi3Int8)
FA_NO_VARIABLES(fmi3SetUInt8, const fmi3UInt8)
FA_NO_VARIABLES(fmi3SetInt16, const fmi3Int16)
FA_NO_VARIABLES(fmi3SetUInt16, const fmi3UInt16)
FA_NO_VARIABLES(fmi3SetInt32, const fmi3Int32)
FA_NO_VARIABLES(fmi3SetUInt32, const fmi3UInt32)
FA_NO_VARIABLES(fmi3SetInt64, const fmi3Int64)
FA_NO_VARIABLES(fmi3SetUInt64, const fmi3UInt64)
FA_NO_VARIABLES(fmi3SetBoolean, const fmi3Boolean)
FA_NO_VARIABLES(fmi3SetString, const fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    (void)instance; (void)valueReferences; (void)valueSizes; (void)values; (void)nValues;
    return nValueReferences == 0 ? fmi3OK : fmi3Error;
}
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    (void)instance; (void)valueReferences; (void)valueSizes; (void)values; (void)nValues;
    return nValueReferences == 0 ? fmi3OK : fmi3Error;
}
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[]) {
    (void)instance; (void)valueReferences; (void)values;
    return nValueReferences == 0 ? fmi3OK : fmi3Error;
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[]) {
    (void)instance; (void)valueReferences; (void)values;
    return nValueReferences == 0 ? fmi3OK : fmi3Error;
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)instance; (void)valueReference; (void)nDependencies;
    return fmi3Error;
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)instance; (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    return fmi3Error;
}

/* FMU state and derivatives: not provided (canGetAndSetFMUState, providesDirectionalDerivatives false) */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) { (void)instance; (void)FMUState; return fmi3Error; }
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) { (void)instance; (void)FMUState; return fmi3Error; }
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) { (void)instance; (void)FMUState; return fmi3Error; }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    (void)instance; (void)FMUState; (void)size;
    return fmi3Error;
}
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size) {
    (void)instance; (void)FMUState; (void)serializedState; (void)size;
    return fmi3Error;
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    (void)instance; (void)serializedState; (void)size; (void)FMUState;
    return fmi3Error;
}
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)instance; (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    return fmi3Error;
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)instance; (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    return fmi3Error;
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) { (void)instance; return fmi3Error; }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) { (void)instance; return fmi3Error; }

/* no clocks */
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
    (void)instance; (void)valueReferences; (void)nValueReferences; (void)intervals; (void)qualifiers;
    return fmi3Error;
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)instance; (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions; (void)qualifiers;
    return fmi3Error;
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    (void)instance; (void)valueReferences; (void)nValueReferences; (void)shifts;
    return fmi3Error;
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)instance; (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    return fmi3Error;
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    (void)instance; (void)valueReferences; (void)nValueReferences; (void)intervals;
    return fmi3Error;
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)instance; (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    return fmi3Error;
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    (void)instance; (void)valueReferences; (void)nValueReferences; (void)shifts;
    return fmi3Error;
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)instance; (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    return fmi3Error;
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { (void)instance; return fmi3OK; }

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    fa_instance *s = (fa_instance *)instance;
    int changed, defined, terminate;
    double next;
    fa_if_event_update(&s->m, &changed, &defined, &next, &terminate);
    *discreteStatesNeedUpdate = fmi3False;
    /* r at solver.r_min, |tip deflection|/r at its divergence limit (their event indicators reached 0): the
       simulation ends there, as flexarm's run */
    *terminateSimulation = terminate ? fmi3True : fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = changed ? fmi3True : fmi3False;
    *nextEventTimeDefined = defined ? fmi3True : fmi3False;
    *nextEventTime = next;
    if (terminate) {
        fa_said_stop(s);
        return fmi3Warning;
    }
    return fa_said_warnings(s) ? fmi3Warning : fmi3OK;
}

/* ------------------------------------------------------------------------------------------ model exchange */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    fa_if_continuous_time_mode(&((fa_instance *)instance)->m);
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    /* an importer that stepped past a validity event indicator's zero without locating it: the event there */
    *enterEventMode = fa_if_validity_changed(&((fa_instance *)instance)->m) ? fmi3True : fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    return fa_status((fa_instance *)instance, fa_if_set_time(&((fa_instance *)instance)->m, time));
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    fa_instance *s = (fa_instance *)instance;
    return fa_status(s, fa_if_set_states(&s->m, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    fa_instance *s = (fa_instance *)instance;
    return fa_status(s, fa_if_get_derivatives(&s->m, derivatives, nContinuousStates));
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    fa_instance *s = (fa_instance *)instance;
    return fa_status(s, fa_if_get_event_indicators(&s->m, eventIndicators, nEventIndicators));
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) {
    fa_instance *s = (fa_instance *)instance;
    return fa_status(s, fa_if_get_states(&s->m, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates) {
    return fa_status((fa_instance *)instance, fa_if_get_nominals(nominals, nContinuousStates));
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    (void)instance;
    *nEventIndicators = FA_NEVENT;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    (void)instance;
    *nContinuousStates = FA_NX;
    return fmi3OK;
}

/* ------------------------------------------------------------------------------------------ co-simulation */
fmi3Status fmi3EnterStepMode(fmi3Instance instance) { (void)instance; return fmi3OK; }

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
    (void)instance; (void)valueReferences; (void)orders; (void)values; (void)nValues;
    return nValueReferences == 0 ? fmi3OK : fmi3Error;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    fa_instance *s = (fa_instance *)instance;
    int result;
    (void)noSetFMUStatePriorToCurrentPoint;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    result = fa_if_do_step(&s->m, currentCommunicationPoint, communicationStepSize);
    *lastSuccessfulTime = s->m.t;
    if (result == FA_STOPPED) {
        /* the arm left the beam model's domain (r at solver.r_min, diverged, where flexarm's run stops): the step ends at
           the crossing, whose state is valid (a warning, not fmi3Discard or fmi3Error: nothing is to be redone),
           and the FMU requests the end of the simulation (terminateSimulation; an early return where the
           importer allows one; lastSuccessfulTime the crossing) */
        *terminateSimulation = fmi3True;
        *earlyReturn = s->early_return ? fmi3True : fmi3False;
        fa_said_stop(s);
        return fmi3Warning;
    }
    if (result == FA_IF_OK && fa_said_warnings(s)) return fmi3Warning;
    return fa_status(s, result);
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)instance; (void)clockReference; (void)activationTime;
    return fmi3Error;
}
