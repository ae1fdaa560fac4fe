/*
 * fmi2_loop.c for FMI 3.0: the closed loop of the FMI 3.0 editions in C (the same connections as
 * CrazyflieSystem.ssp, which holds the 2.0 editions).
 * It loads two extracted FMUs (plant, controller) with dlopen, and in each 1 ms tick t moves the plant's
 * Float64 outputs to the controller, steps the controller over [t, t+h), moves the controller's Int32 outputs
 * to the plant and steps the plant (the order of the project's master, harness/cosim/loop.py). After the
 * last tick it prints the plant Float64 output whose value reference is given, with 17 significant digits.
 * Exit 0 only if every call returned fmi3OK. Every log message is printed as "log [instance] status N: ...".
 *
 * usage: fmi3_loop <steps> <plant dir> <plant id> <plant guid> <controller dir> <controller id>
 *                  <controller guid> <real pairs a:b,...> <integer pairs a:b,...> <printed plant Real vr>
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

/* FMI 3.0's message is plain text; the instance environment is the role's name */
static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String cat, fmi3String msg) {
    (void)cat;
    printf("log [%s] status %d: %s\n", (const char *)env, (int)status, msg);
}

typedef struct {
    const char *role;
    fmi3InstantiateCoSimulationTYPE *instantiate;
    fmi3EnterInitializationModeTYPE *enter;
    fmi3ExitInitializationModeTYPE *leave;
    fmi3DoStepTYPE *do_step;
    fmi3GetFloat64TYPE *get_real;
    fmi3SetFloat64TYPE *set_real;
    fmi3GetInt32TYPE *get_integer;
    fmi3SetInt32TYPE *set_integer;
    fmi3TerminateTYPE *terminate;
    fmi3FreeInstanceTYPE *free_instance;
    fmi3Instance c;
} fmu_t;

#define LOAD(field, sym)                                                                                     \
    if (!(*(void **)&f->field = dlsym(lib, sym))) {                                                          \
        printf("%s: missing symbol %s\n", f->role, sym);                                                     \
        return 0;                                                                                            \
    }

static int open_fmu(fmu_t *f, const char *dir, const char *id, const char *guid) {
    char so[4096], resources[4096];
    snprintf(so, sizeof so, "%s/binaries/x86_64-linux/%s.so", dir, id);
    snprintf(resources, sizeof resources, "%s/resources/", dir);
    void *lib = dlopen(so, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        printf("%s: dlopen failed: %s\n", f->role, dlerror());
        return 0;
    }
    LOAD(instantiate, "fmi3InstantiateCoSimulation")
    LOAD(enter, "fmi3EnterInitializationMode")
    LOAD(leave, "fmi3ExitInitializationMode")
    LOAD(do_step, "fmi3DoStep")
    LOAD(get_real, "fmi3GetFloat64")
    LOAD(set_real, "fmi3SetFloat64")
    LOAD(get_integer, "fmi3GetInt32")
    LOAD(set_integer, "fmi3SetInt32")
    LOAD(terminate, "fmi3Terminate")
    LOAD(free_instance, "fmi3FreeInstance")
    f->c = f->instantiate(f->role, guid, resources, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0,
                          (fmi3InstanceEnvironment)f->role, logger, NULL);
    if (!f->c) {
        printf("%s: fmi3InstantiateCoSimulation returned NULL\n", f->role);
        return 0;
    }
    return 1;
}

/* "a:b,c:d" -> from[] = {a, c}, to[] = {b, d}; returns the count */
static size_t pairs(const char *text, fmi3ValueReference *from, fmi3ValueReference *to, size_t max) {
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
        fmi3Status st_ = (call);                                                                             \
        if (st_ != fmi3OK) {                                                                                 \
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
    fmi3ValueReference rf[MAX], rt[MAX], itf[MAX], itt[MAX];
    size_t nr = pairs(argv[8], rf, rt, MAX), ni = pairs(argv[9], itf, itt, MAX);
    fmi3ValueReference shown = (fmi3ValueReference)atoi(argv[10]);
    fmi3Float64 rv[MAX], value = 0.0;
    fmi3Int32 iv[MAX];
    fmi3Boolean event, terminate, early;
    fmi3Float64 reached;
    fmu_t *both[2] = {&plant, &ctrl};
    for (int i = 0; i < 2; i++) {
        CHECK(both[i]->enter(both[i]->c, fmi3False, 0.0, 0.0, fmi3False, 0.0), both[i],
              "fmi3EnterInitializationMode");
        CHECK(both[i]->leave(both[i]->c), both[i], "fmi3ExitInitializationMode");
    }
    const double h = 1e-3;
    for (k = 0; k < steps; k++) {
        double t = k * h;
        CHECK(plant.get_real(plant.c, rf, nr, rv, nr), &plant, "fmi3GetFloat64");
        CHECK(ctrl.set_real(ctrl.c, rt, nr, rv, nr), &ctrl, "fmi3SetFloat64");
        CHECK(ctrl.do_step(ctrl.c, t, h, fmi3True, &event, &terminate, &early, &reached), &ctrl, "fmi3DoStep");
        CHECK(ctrl.get_integer(ctrl.c, itf, ni, iv, ni), &ctrl, "fmi3GetInt32");
        CHECK(plant.set_integer(plant.c, itt, ni, iv, ni), &plant, "fmi3SetInt32");
        CHECK(plant.do_step(plant.c, t, h, fmi3True, &event, &terminate, &early, &reached), &plant, "fmi3DoStep");
    }
    CHECK(plant.get_real(plant.c, &shown, 1, &value, 1), &plant, "fmi3GetFloat64");
    printf("plant real vr %u = %.17g at t = %.3f s\n", shown, value, steps * h);
    for (int i = 0; i < 2; i++) {
        CHECK(both[i]->terminate(both[i]->c), both[i], "fmi3Terminate");
        both[i]->free_instance(both[i]->c);
    }
    printf("ok\n");
    return 0;
}
