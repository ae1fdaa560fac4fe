/*
 * The project's FMI 3.0 loader: the binaries/x86_64-linux/<modelIdentifier>.so of each FMI 3.0 FMU that
 * `cfsim build --fmi 3` writes. It is fmi2_loader.c's idea for FMI 3.0 (read that file's comment): on the first
 * fmi3Instantiate* it finds and starts Python (python_start.c), opens pythonfmu3's wrapper, shipped beside it
 * as pythonfmu3-export.so, and from then on every FMI 3.0 call goes to the wrapper. A failure is said through
 * the host's logMessage callback before the instantiate function returns NULL. The model's module is imported
 * before the wrapper is asked to, because pythonfmu3 0.3.4's wrapper crashes on a model that fails to import.
 *
 * FMI 3.0 has 75 functions. The three instantiate functions and fmi3GetVersion are written out; the other 71
 * are forwarded by a jump through a pointer that is filled from the wrapper (x86-64 only, which is the one
 * platform this library is built for): the arguments stay in the registers and on the stack as the host put
 * them, so no signature can be copied wrong. Before the wrapper is open, each returns fmi3Error.
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#include <dlfcn.h>
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include "fmi3Functions.h"
#include "python_start.h"

#if !defined(__x86_64__) || !defined(__ELF__)
#error "fmi3_loader.c forwards calls with x86-64 ELF jumps"
#endif

#define WRAPPER_NAME "pythonfmu3-export.so"
#define MSG_MAX LOADER_MSG_MAX

#define FMI3_FORWARDED(X) \
    X(fmi3ActivateModelPartition) X(fmi3CompletedIntegratorStep) X(fmi3DeserializeFMUState) \
    X(fmi3DoStep) X(fmi3EnterConfigurationMode) X(fmi3EnterContinuousTimeMode) X(fmi3EnterEventMode) \
    X(fmi3EnterInitializationMode) X(fmi3EnterStepMode) X(fmi3EvaluateDiscreteStates) \
    X(fmi3ExitConfigurationMode) X(fmi3ExitInitializationMode) X(fmi3FreeFMUState) X(fmi3FreeInstance) \
    X(fmi3GetAdjointDerivative) X(fmi3GetBinary) X(fmi3GetBoolean) X(fmi3GetClock) \
    X(fmi3GetContinuousStateDerivatives) X(fmi3GetContinuousStates) X(fmi3GetDirectionalDerivative) \
    X(fmi3GetEventIndicators) X(fmi3GetFMUState) X(fmi3GetFloat32) X(fmi3GetFloat64) X(fmi3GetInt16) \
    X(fmi3GetInt32) X(fmi3GetInt64) X(fmi3GetInt8) X(fmi3GetIntervalDecimal) X(fmi3GetIntervalFraction) \
    X(fmi3GetNominalsOfContinuousStates) X(fmi3GetNumberOfContinuousStates) \
    X(fmi3GetNumberOfEventIndicators) X(fmi3GetNumberOfVariableDependencies) X(fmi3GetOutputDerivatives) \
    X(fmi3GetShiftDecimal) X(fmi3GetShiftFraction) X(fmi3GetString) X(fmi3GetUInt16) X(fmi3GetUInt32) \
    X(fmi3GetUInt64) X(fmi3GetUInt8) X(fmi3GetVariableDependencies) X(fmi3Reset) \
    X(fmi3SerializeFMUState) X(fmi3SerializedFMUStateSize) X(fmi3SetBinary) X(fmi3SetBoolean) \
    X(fmi3SetClock) X(fmi3SetContinuousStates) X(fmi3SetDebugLogging) X(fmi3SetFMUState) \
    X(fmi3SetFloat32) X(fmi3SetFloat64) X(fmi3SetInt16) X(fmi3SetInt32) X(fmi3SetInt64) X(fmi3SetInt8) \
    X(fmi3SetIntervalDecimal) X(fmi3SetIntervalFraction) X(fmi3SetShiftDecimal) X(fmi3SetShiftFraction) \
    X(fmi3SetString) X(fmi3SetTime) X(fmi3SetUInt16) X(fmi3SetUInt32) X(fmi3SetUInt64) X(fmi3SetUInt8) \
    X(fmi3Terminate) X(fmi3UpdateDiscreteStates)

/* Before the wrapper is open: fmi3Error (3) for every status function. */
__attribute__((used, visibility("hidden"))) int cfsim_fmi3_not_loaded(void) { return fmi3Error; }

#define POINTER(name) __attribute__((used, visibility("hidden"))) void *cfsim_p_##name = (void *)cfsim_fmi3_not_loaded;
FMI3_FORWARDED(POINTER)

#define JUMP(name)                                                                                           \
    __asm__(".text\n.globl " #name "\n.type " #name ", @function\n" #name ":\n"                          \
            "\tendbr64\n\tjmp *cfsim_p_" #name "(%rip)\n.size " #name ", .-" #name "\n");
FMI3_FORWARDED(JUMP)

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static void *wrapper;
static fmi3InstantiateCoSimulationTYPE *p_instantiate_cs;
static fmi3InstantiateModelExchangeTYPE *p_instantiate_me;
static fmi3InstantiateScheduledExecutionTYPE *p_instantiate_se;

static void report(fmi3LogMessageCallback log, fmi3InstanceEnvironment env, const char *what, const char *msg) {
    char text[MSG_MAX + 128];
    snprintf(text, sizeof text, "%s: %s", what, msg); /* FMI 3.0's message is plain text, no format */
    if (log)
        log(env, fmi3Error, "logStatusError", text);
    else
        fprintf(stderr, "%s\n", text);
}

#define LOOKUP(name)                                                                                         \
    if (!(cfsim_p_##name = dlsym(h, #name))) missing = #name;
static int open_wrapper(const char *binaries, char *why, size_t size) {
    if (wrapper) return 1;
    char path[PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/%s", binaries, WRAPPER_NAME);
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        snprintf(why, size, "cannot load pythonfmu3's wrapper: %s", dlerror());
        return 0;
    }
    const char *missing = NULL;
    FMI3_FORWARDED(LOOKUP)
    if (!(*(void **)&p_instantiate_cs = dlsym(h, "fmi3InstantiateCoSimulation"))) missing = "CoSimulation";
    if (!(*(void **)&p_instantiate_me = dlsym(h, "fmi3InstantiateModelExchange"))) missing = "ModelExchange";
    if (!(*(void **)&p_instantiate_se = dlsym(h, "fmi3InstantiateScheduledExecution"))) missing = "Scheduled";
    if (missing) {
        snprintf(why, size, "pythonfmu3's wrapper %s has no %s", path, missing);
        return 0;
    }
    wrapper = h;
    return 1;
}

/* Python started and the wrapper open, or the reason in why; resources gets the resource folder. */
static int prepare(fmi3String resource_path, char *resources, size_t rsize, char *why, size_t size) {
    char binaries[PATH_MAX];
    if (!loader_own_dir(binaries, sizeof binaries)) {
        snprintf(why, size, "the FMU loader cannot tell which file it was loaded from");
        return 0;
    }
    loader_resources_dir(resource_path, binaries, resources, rsize);
    if (!loader_start_python(resources, why, size)) return 0;
    pthread_mutex_lock(&lock);
    int ok = open_wrapper(binaries, why, size);
    pthread_mutex_unlock(&lock);
    if (!ok) return 0;
    loader_check_numpy(why, size);
    if (why[0]) return 0;
    /* pythonfmu3 0.3.4's wrapper does not survive a model that fails to import (it dereferences the NULL
     * module: SIGSEGV in PySlaveInstance's constructor), so the import is tried here first. */
    loader_check_model(resources, why, size);
    return why[0] == '\0';
}

static void explain_null(fmi3LogMessageCallback log, fmi3InstanceEnvironment env, const char *what,
                         const char *resources) {
    char why[MSG_MAX];
    loader_check_model(resources, why, sizeof why);
    report(log, env, what,
           why[0] ? why : "pythonfmu3's instantiate returned NULL (its messages, if any, are above)");
}

FMI3_Export const char *fmi3GetVersion(void) { return fmi3Version; }

FMI3_Export fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference requiredIntermediateVariables[], size_t nRequiredIntermediateVariables,
    fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage,
    fmi3IntermediateUpdateCallback intermediateUpdate) {
    char resources[PATH_MAX + 32], why[MSG_MAX];
    const char *what = "fmi3InstantiateCoSimulation";
    if (!prepare(resourcePath, resources, sizeof resources, why, sizeof why)) {
        report(logMessage, instanceEnvironment, what, why);
        return NULL;
    }
    fmi3Instance c = p_instantiate_cs(instanceName, instantiationToken, resourcePath, visible, loggingOn,
                                      eventModeUsed, earlyReturnAllowed, requiredIntermediateVariables,
                                      nRequiredIntermediateVariables, instanceEnvironment, logMessage,
                                      intermediateUpdate);
    if (!c) explain_null(logMessage, instanceEnvironment, what, resources);
    return c;
}

FMI3_Export fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                                      fmi3String resourcePath, fmi3Boolean visible,
                                                      fmi3Boolean loggingOn,
                                                      fmi3InstanceEnvironment instanceEnvironment,
                                                      fmi3LogMessageCallback logMessage) {
    char resources[PATH_MAX + 32], why[MSG_MAX];
    const char *what = "fmi3InstantiateModelExchange";
    if (!prepare(resourcePath, resources, sizeof resources, why, sizeof why)) {
        report(logMessage, instanceEnvironment, what, why);
        return NULL;
    }
    fmi3Instance c = p_instantiate_me(instanceName, instantiationToken, resourcePath, visible, loggingOn,
                                      instanceEnvironment, logMessage);
    if (!c) explain_null(logMessage, instanceEnvironment, what, resources);
    return c;
}

FMI3_Export fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage,
    fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lockPreemption,
    fmi3UnlockPreemptionCallback unlockPreemption) {
    char resources[PATH_MAX + 32], why[MSG_MAX];
    const char *what = "fmi3InstantiateScheduledExecution";
    if (!prepare(resourcePath, resources, sizeof resources, why, sizeof why)) {
        report(logMessage, instanceEnvironment, what, why);
        return NULL;
    }
    fmi3Instance c = p_instantiate_se(instanceName, instantiationToken, resourcePath, visible, loggingOn,
                                      instanceEnvironment, logMessage, clockUpdate, lockPreemption,
                                      unlockPreemption);
    if (!c) explain_null(logMessage, instanceEnvironment, what, resources);
    return c;
}
