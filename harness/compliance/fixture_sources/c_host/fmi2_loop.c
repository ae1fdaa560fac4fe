/*
 * The closed loop of CrazyflieSystem.ssp in C: the gate's stand-in for an FMI tool that flies the system.
 * It loads two extracted FMUs (plant, controller) with dlopen, and in each 1 ms tick t moves the plant's
 * Real outputs to the controller, steps the controller over [t, t+h), moves the controller's Integer outputs
 * to the plant and steps the plant (the order of the project's master, harness/cosim/loop.py). After the
 * last tick it prints the plant Real output whose value reference is given, with 17 significant digits.
 * Exit 0 only if every call returned fmi2OK. Every log message is printed as "log [instance] status N: ...".
 *
 * usage: fmi2_loop <steps> <plant dir> <plant id> <plant guid> <controller dir> <controller id>
 *                  <controller guid> <real pairs a:b,...> <integer pairs a:b,...> <printed plant Real vr>
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String cat,
                   fmi2String msg, ...) {
    (void)env;
    (void)cat;
    va_list ap;
    va_start(ap, msg);
    printf("log [%s] status %d: ", name, (int)status);
    vprintf(msg, ap);
    printf("\n");
    va_end(ap);
}

typedef struct {
    const char *role;
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *leave;
    fmi2DoStepTYPE *do_step;
    fmi2GetRealTYPE *get_real;
    fmi2SetRealTYPE *set_real;
    fmi2GetIntegerTYPE *get_integer;
    fmi2SetIntegerTYPE *set_integer;
    fmi2TerminateTYPE *terminate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2Component c;
} fmu_t;

#define LOAD(field, sym)                                                                                     \
    if (!(*(void **)&f->field = dlsym(lib, sym))) {                                                          \
        printf("%s: missing symbol %s\n", f->role, sym);                                                     \
        return 0;                                                                                            \
    }

static fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static int open_fmu(fmu_t *f, const char *dir, const char *id, const char *guid) {
    char so[4096], resources[4096];
    snprintf(so, sizeof so, "%s/binaries/linux64/%s.so", dir, id);
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    void *lib = dlopen(so, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        printf("%s: dlopen failed: %s\n", f->role, dlerror());
        return 0;
    }
    LOAD(instantiate, "fmi2Instantiate")
    LOAD(setup, "fmi2SetupExperiment")
    LOAD(enter, "fmi2EnterInitializationMode")
    LOAD(leave, "fmi2ExitInitializationMode")
    LOAD(do_step, "fmi2DoStep")
    LOAD(get_real, "fmi2GetReal")
    LOAD(set_real, "fmi2SetReal")
    LOAD(get_integer, "fmi2GetInteger")
    LOAD(set_integer, "fmi2SetInteger")
    LOAD(terminate, "fmi2Terminate")
    LOAD(free_instance, "fmi2FreeInstance")
    f->c = f->instantiate(f->role, fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2False);
    if (!f->c) {
        printf("%s: fmi2Instantiate returned NULL\n", f->role);
        return 0;
    }
    return 1;
}

/* "a:b,c:d" -> from[] = {a, c}, to[] = {b, d}; returns the count */
static size_t pairs(const char *text, fmi2ValueReference *from, fmi2ValueReference *to, size_t max) {
    size_t n = 0;
    const char *p = text;
    while (*p && n < max) {
        unsigned a, b;
        int used = 0;
        if (sscanf(p, "%u:%u%n", &a, &b, &used) != 2) break;
        from[n] = a;
        to[n++] = b;
        p += used;
        if (*p == ',') p++;
    }
    return n;
}

#define CHECK(call, f, what)                                                                                 \
    do {                                                                                                     \
        fmi2Status st_ = (call);                                                                             \
        if (st_ != fmi2OK) {                                                                                 \
            printf("%s: %s returned status %d at step %ld\n", (f)->role, what, (int)st_, k);                 \
            return 4;                                                                                        \
        }                                                                                                    \
    } while (0)

int main(int argc, char **argv) {
    if (argc != 11) {
        fprintf(stderr,
                "usage: %s <steps> <plant dir> <plant id> <plant guid> <controller dir> <controller id> "
                "<controller guid> <real pairs a:b,...> <integer pairs a:b,...> <printed plant Real vr>\n",
                argv[0]);
        return 2;
    }
    long steps = atol(argv[1]), k = -1;
    fmu_t plant = {.role = "plant"}, ctrl = {.role = "controller"};
    if (!open_fmu(&plant, argv[2], argv[3], argv[4]) || !open_fmu(&ctrl, argv[5], argv[6], argv[7])) return 3;
    enum { MAX = 64 };
    fmi2ValueReference rf[MAX], rt[MAX], itf[MAX], itt[MAX];
    size_t nr = pairs(argv[8], rf, rt, MAX), ni = pairs(argv[9], itf, itt, MAX);
    fmi2ValueReference shown = (fmi2ValueReference)atoi(argv[10]);
    fmi2Real rv[MAX], value = 0.0;
    fmi2Integer iv[MAX];
    fmu_t *both[2] = {&plant, &ctrl};
    for (int i = 0; i < 2; i++) {
        CHECK(both[i]->setup(both[i]->c, fmi2False, 0.0, 0.0, fmi2False, 0.0), both[i], "fmi2SetupExperiment");
        CHECK(both[i]->enter(both[i]->c), both[i], "fmi2EnterInitializationMode");
        CHECK(both[i]->leave(both[i]->c), both[i], "fmi2ExitInitializationMode");
    }
    const double h = 1e-3;
    for (k = 0; k < steps; k++) {
        double t = k * h;
        CHECK(plant.get_real(plant.c, rf, nr, rv), &plant, "fmi2GetReal");
        CHECK(ctrl.set_real(ctrl.c, rt, nr, rv), &ctrl, "fmi2SetReal");
        CHECK(ctrl.do_step(ctrl.c, t, h, fmi2True), &ctrl, "fmi2DoStep");
        CHECK(ctrl.get_integer(ctrl.c, itf, ni, iv), &ctrl, "fmi2GetInteger");
        CHECK(plant.set_integer(plant.c, itt, ni, iv), &plant, "fmi2SetInteger");
        CHECK(plant.do_step(plant.c, t, h, fmi2True), &plant, "fmi2DoStep");
    }
    CHECK(plant.get_real(plant.c, &shown, 1, &value), &plant, "fmi2GetReal");
    printf("plant real vr %u = %.17g at t = %.3f s\n", shown, value, steps * h);
    for (int i = 0; i < 2; i++) {
        CHECK(both[i]->terminate(both[i]->c), both[i], "fmi2Terminate");
        both[i]->free_instance(both[i]->c);
    }
    printf("ok\n");
    return 0;
}
