/*
 * The project's FMI 2.0 loader: the binaries/linux64/<modelIdentifier>.so of each FMU that cfsim builds.
 *
 * pythonfmu's wrapper (shipped beside this library as pythonfmu-export.so) leaves Python's symbols undefined,
 * so a host that is not Python cannot load it unless the user preloads libpython and points the interpreter
 * at its home and at numpy (docs/FMI_USAGE.md). This library does that itself, on the first fmi2Instantiate:
 *
 *   1. If the process already runs an initialised Python (fmpy, libcosimpy, ...), that one is used as is.
 *   2. Otherwise libpython is looked for: in $CFSIM_LIBPYTHON if set (files or folders, ':'-separated; then
 *      nowhere else, as the user chose), else at the path recorded at build time in
 *      resources/cfsim_python.txt, else under its usual names and folders. It is opened with RTLD_GLOBAL, so
 *      that the wrapper and numpy's extension modules resolve against it.
 *   3. The interpreter starts with the recorded home and sys.path (an environment with numpy) when it is the
 *      recorded libpython; any other libpython runs with its own installation (its home is found from where
 *      the library lies) plus $PYTHONPATH.
 *   4. The wrapper is opened and every FMI call is handed to it unchanged; the component it returns is the
 *      one the host sees.
 *
 * Whatever stops this logs a sentence through the host's logger callback before fmi2Instantiate returns
 * NULL: no libpython found (and where it looked), a Python that is too old, a Python without numpy, the
 * model's import error (the traceback's last line).
 *
 * The interpreter that this library starts is never finalised: it lives until the process exits, so the
 * wrapper's teardown (which runs only for an interpreter the wrapper started itself) never runs.
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#include <dlfcn.h>
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "python_start.h"

#define WRAPPER_NAME "pythonfmu-export.so"
#define MSG_MAX LOADER_MSG_MAX

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static void *wrapper; /* pythonfmu's wrapper, once opened */

/* ---- messages through the host's logger ---- */
static void report(const fmi2CallbackFunctions *cb, fmi2String instance, fmi2Status status, const char *msg) {
    char escaped[2 * MSG_MAX]; /* the logger takes a printf format */
    loader_escape_percent(msg, escaped, sizeof escaped);
    const char *category = status == fmi2OK ? "logAll" : "logStatusError";
    if (cb && cb->logger)
        cb->logger(cb->componentEnvironment, instance ? instance : "", status, category, escaped);
    else
        fprintf(stderr, "%s: %s\n", instance ? instance : "FMU", msg);
}

/* ---- the wrapper ---- */
#define FMI2_STATUS_CALLS(X)                                                                                 \
    X(fmi2SetDebugLogging, (fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]), (c, on, n, cat)) \
    X(fmi2SetupExperiment, (fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd,         \
                            fmi2Real t1), (c, td, tol, t0, sd, t1))                                              \
    X(fmi2EnterInitializationMode, (fmi2Component c), (c))                                                   \
    X(fmi2ExitInitializationMode, (fmi2Component c), (c))                                                    \
    X(fmi2Terminate, (fmi2Component c), (c))                                                                 \
    X(fmi2Reset, (fmi2Component c), (c))                                                                     \
    X(fmi2GetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]), (c, vr, n, v))     \
    X(fmi2GetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]), (c, vr, n, v)) \
    X(fmi2GetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]), (c, vr, n, v)) \
    X(fmi2GetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]), (c, vr, n, v)) \
    X(fmi2SetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]), (c, vr, n, v)) \
    X(fmi2SetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]),       \
      (c, vr, n, v))                                                                                         \
    X(fmi2SetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]),       \
      (c, vr, n, v))                                                                                         \
    X(fmi2SetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]),         \
      (c, vr, n, v))                                                                                         \
    X(fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))                                           \
    X(fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate s), (c, s))                                            \
    X(fmi2FreeFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))                                          \
    X(fmi2SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, size_t *size), (c, s, size))             \
    X(fmi2SerializeFMUstate, (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size), (c, s, b, size))   \
    X(fmi2DeSerializeFMUstate, (fmi2Component c, const fmi2Byte b[], size_t size, fmi2FMUstate *s),          \
      (c, b, size, s))                                                                                       \
    X(fmi2GetDirectionalDerivative, (fmi2Component c, const fmi2ValueReference u[], size_t nu,               \
                                     const fmi2ValueReference k[], size_t nk, const fmi2Real dk[],           \
                                     fmi2Real du[]), (c, u, nu, k, nk, dk, du))                              \
    X(fmi2SetRealInputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n,                \
                                    const fmi2Integer order[], const fmi2Real v[]), (c, vr, n, order, v))     \
    X(fmi2GetRealOutputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n,               \
                                     const fmi2Integer order[], fmi2Real v[]), (c, vr, n, order, v))          \
    X(fmi2DoStep, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior), (c, t, h, no_prior))     \
    X(fmi2CancelStep, (fmi2Component c), (c))                                                                \
    X(fmi2GetStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Status *v), (c, s, v))                    \
    X(fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Real *v), (c, s, v))                  \
    X(fmi2GetIntegerStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Integer *v), (c, s, v))            \
    X(fmi2GetBooleanStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v), (c, s, v))            \
    X(fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind s, fmi2String *v), (c, s, v))

#define DECLARE(name, params, args) static name##TYPE *p_##name;
FMI2_STATUS_CALLS(DECLARE)
static fmi2InstantiateTYPE *p_fmi2Instantiate;
static fmi2FreeInstanceTYPE *p_fmi2FreeInstance;

/* A call before any instance exists (or after a failed instantiate) has no wrapper to go to. */
#define FORWARD(name, params, args)                                                                          \
    FMI2_Export fmi2Status name params {                                                                     \
        if (!p_##name) return fmi2Error;                                                                     \
        return p_##name args;                                                                                \
    }
FMI2_STATUS_CALLS(FORWARD)

#define LOOKUP(name, params, args)                                                                           \
    if (!(*(void **)&p_##name = dlsym(h, #name))) missing = #name;
static int open_wrapper(const char *binaries, char *why, size_t size) {
    if (wrapper) return 1;
    char path[PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/%s", binaries, WRAPPER_NAME);
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        snprintf(why, size, "cannot load pythonfmu's wrapper: %s", dlerror());
        return 0;
    }
    const char *missing = NULL;
    FMI2_STATUS_CALLS(LOOKUP)
    if (!(*(void **)&p_fmi2Instantiate = dlsym(h, "fmi2Instantiate"))) missing = "fmi2Instantiate";
    if (!(*(void **)&p_fmi2FreeInstance = dlsym(h, "fmi2FreeInstance"))) missing = "fmi2FreeInstance";
    if (missing) {
        snprintf(why, size, "pythonfmu's wrapper %s has no %s", path, missing);
        return 0;
    }
    wrapper = h;
    return 1;
}

FMI2_Export const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

FMI2_Export const char *fmi2GetVersion(void) { return fmi2Version; }

FMI2_Export fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                          fmi2String fmuResourceLocation,
                                          const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                                          fmi2Boolean loggingOn) {
    char binaries[PATH_MAX], resources[PATH_MAX + 32], why[MSG_MAX], msg[MSG_MAX + 256];
    if (!loader_own_dir(binaries, sizeof binaries)) {
        report(functions, instanceName, fmi2Error, "the FMU loader cannot tell which file it was loaded from");
        return NULL;
    }
    loader_resources_dir(fmuResourceLocation, binaries, resources, sizeof resources);
    int ok = loader_start_python(resources, why, sizeof why);
    if (ok) {
        pthread_mutex_lock(&lock);
        ok = open_wrapper(binaries, why, sizeof why);
        pthread_mutex_unlock(&lock);
    }
    if (ok) loader_check_numpy(why, sizeof why);
    if (!ok || why[0]) {
        snprintf(msg, sizeof msg, "fmi2Instantiate: %s", why);
        report(functions, instanceName, fmi2Error, msg);
        return NULL;
    }
    fmi2Component c =
        p_fmi2Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn);
    if (c) return c;
    /* pythonfmu's own message, if any, came first; this one names the cause when it is the model's import. */
    loader_check_model(resources, why, sizeof why);
    snprintf(msg, sizeof msg, "fmi2Instantiate: %s",
             why[0] ? why : "pythonfmu's fmi2Instantiate returned NULL (its messages, if any, are above)");
    report(functions, instanceName, fmi2Error, msg);
    return NULL;
}

FMI2_Export void fmi2FreeInstance(fmi2Component c) {
    if (p_fmi2FreeInstance && c) p_fmi2FreeInstance(c);
}
