/*
 * How the project's FMU loaders (fmi2_loader.c, fmi3_loader.c) find and start Python; see fmi2_loader.c for
 * the whole story. Compiled into each loader library, so every FMU's loader has its own copy of this state;
 * the interpreter itself is one per process (a second loader finds it running and uses it).
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#include <dlfcn.h>
#include <limits.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "python_start.h"

#define CONFIG_NAME "cfsim_python.txt"
#define OVERRIDE_VAR "CFSIM_LIBPYTHON"
#define NEWEST_MINOR 20
#define MSG_MAX LOADER_MSG_MAX

/* ---- the Python C API, resolved at run time (the library links no libpython) ---- */
typedef void PyObj;
static struct {
    int (*IsInitialized)(void);
    void (*InitializeEx)(int);
    const char *(*GetVersion)(void);
    void *(*EvalSaveThread)(void);
    int (*GILStateEnsure)(void);
    void (*GILStateRelease)(int);
    PyObj *(*DictNew)(void);
    PyObj *(*DictGetItemString)(PyObj *, const char *);
    int (*DictSetItemString)(PyObj *, const char *, PyObj *);
    PyObj *(*EvalGetBuiltins)(void);
    PyObj *(*RunStringFlags)(const char *, int, PyObj *, PyObj *, void *);
    const char *(*UnicodeAsUTF8AndSize)(PyObj *, ssize_t *);
    void (*ErrPrint)(void);
    void (*DecRef)(PyObj *);
} py;

#define PY_FILE_INPUT 257 /* Py_file_input, the same in every CPython 3 */

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static int python_ready;             /* 1 once an initialised interpreter is known and py is filled */
static char python_error[MSG_MAX];   /* why Python could not be started (sticky: it cannot be retried) */

/* ---- messages ---- */
void loader_escape_percent(const char *msg, char *out, size_t size) {
    size_t j = 0;
    for (size_t i = 0; msg[i] && j + 2 < size; i++) {
        if (msg[i] == '%') out[j++] = '%';
        out[j++] = msg[i];
    }
    out[j] = '\0';
}

static void appendf(char *buf, size_t size, const char *fmt, ...) {
    size_t used = strlen(buf);
    if (used + 1 >= size) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf + used, size - used, fmt, ap);
    va_end(ap);
}

/* ---- the FMU's own files ---- */
static int is_file(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static int is_dir(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

/* The folder this library was loaded from (binaries/linux64 of the extracted FMU). */
int loader_own_dir(char *out, size_t size) {
    Dl_info info;
    char real[PATH_MAX];
    if (!dladdr((void *)&loader_own_dir, &info) || !info.dli_fname || !realpath(info.dli_fname, real)) return 0;
    char *slash = strrchr(real, '/');
    if (!slash) return 0;
    *slash = '\0';
    snprintf(out, size, "%s", real);
    return 1;
}

static int hexval(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* The resources folder: from the host's fmuResourceLocation (a file: URI), else beside binaries/. */
void loader_resources_dir(const char *uri, const char *binaries, char *out, size_t size) {
    out[0] = '\0';
    if (uri && uri[0] == '/' && is_dir(uri)) { /* FMI 3.0: a path, with a trailing separator */
        snprintf(out, size, "%s", uri);
        size_t n = strlen(out);
        while (n > 1 && out[n - 1] == '/') out[--n] = '\0';
        return;
    }
    if (uri && strncmp(uri, "file:", 5) == 0) {
        const char *p = uri + 5;
        if (strncmp(p, "///", 3) == 0)
            p += 2;
        else if (strncmp(p, "//localhost/", 12) == 0)
            p += 11;
        size_t j = 0;
        for (; *p && j + 1 < size; p++) {
            if (*p == '%' && hexval(p[1]) >= 0 && hexval(p[2]) >= 0) {
                out[j++] = (char)(hexval(p[1]) * 16 + hexval(p[2]));
                p += 2;
            } else {
                out[j++] = *p;
            }
        }
        out[j] = '\0';
        while (j > 1 && out[j - 1] == '/') out[--j] = '\0';
        if (is_dir(out)) return;
    }
    snprintf(out, size, "%s/../../resources", binaries);
}

/* The first value of `key` in resources/cfsim_python.txt (key=value lines), or "" */
static void config_value(const char *config, const char *key, char *out, size_t size) {
    out[0] = '\0';
    FILE *f = fopen(config, "r");
    if (!f) return;
    char line[PATH_MAX + 64];
    size_t klen = strlen(key);
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = '\0';
        if (strncmp(line, key, klen) == 0 && line[klen] == '=') {
            snprintf(out, size, "%s", line + klen + 1);
            break;
        }
    }
    fclose(f);
}

/* ---- finding libpython ---- */
static int parse_version(const char *text, int *major, int *minor) {
    return text && sscanf(text, "%d.%d", major, minor) == 2;
}

typedef struct {
    int min_major, min_minor;
    char *looked;       /* where it looked, for the message */
    size_t looked_size;
    char *too_old;      /* libraries found but too old */
    size_t too_old_size;
} search_t;

/* Try one candidate: open it locally, check its version, then make its symbols global. 1 if taken. */
static int try_libpython(const char *candidate, search_t *s, char *chosen, size_t chosen_size) {
    appendf(s->looked, s->looked_size, "%s%s", s->looked[0] ? ", " : "", candidate);
    /* A path that is not there is skipped without dlopen (dlopen would say the same, less clearly). */
    if (strchr(candidate, '/') && !is_file(candidate)) return 0;
    void *h = dlopen(candidate, RTLD_NOW | RTLD_LOCAL);
    if (!h) return 0;
    const char *(*version)(void) = (const char *(*)(void))dlsym(h, "Py_GetVersion");
    int major = 0, minor = 0;
    if (!version || !parse_version(version(), &major, &minor)) {
        dlclose(h);
        return 0;
    }
    if (major != s->min_major || minor < s->min_minor) {
        appendf(s->too_old, s->too_old_size, "%s%s is Python %d.%d", s->too_old[0] ? "; " : "", candidate,
                major, minor);
        dlclose(h); /* never made global: its symbols cannot shadow the one taken later */
        return 0;
    }
    /* Promote to RTLD_GLOBAL: pythonfmu's wrapper and numpy's extensions resolve Py* symbols globally. */
    if (!dlopen(candidate, RTLD_NOW | RTLD_NOLOAD | RTLD_GLOBAL)) {
        dlclose(h);
        return 0;
    }
    Dl_info info;
    if (dladdr((void *)version, &info) && info.dli_fname && realpath(info.dli_fname, chosen)) return 1;
    snprintf(chosen, chosen_size, "%s", candidate);
    return 1;
}

static int search_folder(const char *dir, search_t *s, char *chosen, size_t size) {
    char path[PATH_MAX];
    for (int minor = NEWEST_MINOR; minor >= s->min_minor; minor--) {
        snprintf(path, sizeof path, "%s/libpython%d.%d.so.1.0", dir, s->min_major, minor);
        if (is_file(path) && try_libpython(path, s, chosen, size)) return 1;
    }
    appendf(s->looked, s->looked_size, "%s%s/libpython3.*.so.1.0", s->looked[0] ? ", " : "", dir);
    return 0;
}

static int find_libpython(const char *recorded, search_t *s, char *chosen, size_t size, int *overridden) {
    const char *override = getenv(OVERRIDE_VAR);
    *overridden = override && *override;
    if (*overridden) {
        char list[4 * PATH_MAX];
        snprintf(list, sizeof list, "%s", override);
        for (char *save = NULL, *item = strtok_r(list, ":", &save); item; item = strtok_r(NULL, ":", &save)) {
            if (is_dir(item) ? search_folder(item, s, chosen, size) : try_libpython(item, s, chosen, size))
                return 1;
        }
        return 0;
    }
    if (recorded[0] && try_libpython(recorded, s, chosen, size)) return 1;
    /* The dynamic loader's own search (LD_LIBRARY_PATH, ld.so.cache, /lib, /usr/lib), newest first ... */
    char name[64];
    for (int minor = NEWEST_MINOR; minor >= s->min_minor; minor--) {
        snprintf(name, sizeof name, "libpython%d.%d.so.1.0", s->min_major, minor);
        void *h = dlopen(name, RTLD_NOW | RTLD_LOCAL);
        if (h) {
            int taken = try_libpython(name, s, chosen, size);
            dlclose(h);
            if (taken) return 1;
        }
    }
    appendf(s->looked, s->looked_size, ", the dynamic loader's search for libpython%d.%d..%d.so.1.0",
            s->min_major, s->min_minor, NEWEST_MINOR);
    /* ... then folders that source and pyenv-style installs use and ld.so.cache often lacks. */
    const char *folders[] = {"/usr/local/lib", "/usr/lib64", "/opt/python/lib", NULL};
    for (int i = 0; folders[i]; i++)
        if (search_folder(folders[i], s, chosen, size)) return 1;
    return 0;
}

/* The installation prefix of a libpython: the nearest parent holding lib/python3.X/os.py. */
static int python_home(const char *lib, int major, int minor, char *out, size_t size) {
    char dir[PATH_MAX], probe[PATH_MAX + 64];
    snprintf(dir, sizeof dir, "%s", lib);
    for (char *slash = strrchr(dir, '/'); slash; slash = strrchr(dir, '/')) {
        *slash = '\0';
        snprintf(probe, sizeof probe, "%s/lib/python%d.%d/os.py", dir[0] ? dir : "", major, minor);
        if (is_file(probe)) {
            snprintf(out, size, "%s", dir[0] ? dir : "/");
            return 1;
        }
    }
    return 0;
}

#define RESOLVE(field, name)                                                                                 \
    do {                                                                                                     \
        *(void **)&py.field = dlsym(scope, name);                                                            \
        if (!py.field) {                                                                                     \
            snprintf(python_error, sizeof python_error, "libpython %s lacks the function %s", where, name); \
            return 0;                                                                                        \
        }                                                                                                    \
    } while (0)

static int resolve_api(void *scope, const char *where) {
    RESOLVE(IsInitialized, "Py_IsInitialized");
    RESOLVE(InitializeEx, "Py_InitializeEx");
    RESOLVE(GetVersion, "Py_GetVersion");
    RESOLVE(EvalSaveThread, "PyEval_SaveThread");
    RESOLVE(GILStateEnsure, "PyGILState_Ensure");
    RESOLVE(GILStateRelease, "PyGILState_Release");
    RESOLVE(DictNew, "PyDict_New");
    RESOLVE(DictGetItemString, "PyDict_GetItemString");
    RESOLVE(DictSetItemString, "PyDict_SetItemString");
    RESOLVE(EvalGetBuiltins, "PyEval_GetBuiltins");
    RESOLVE(RunStringFlags, "PyRun_StringFlags");
    RESOLVE(UnicodeAsUTF8AndSize, "PyUnicode_AsUTF8AndSize");
    RESOLVE(ErrPrint, "PyErr_Print");
    RESOLVE(DecRef, "Py_DecRef");
    return 1;
}

/* Run Python code (GIL held) in a fresh namespace holding `arg` (hex of UTF-8 bytes); return the str it
 * leaves in `result`, or "" (copied to out). */
static void run_python(const char *code, const char *arg_hex, char *out, size_t size) {
    out[0] = '\0';
    PyObj *ns = py.DictNew();
    if (!ns) return;
    py.DictSetItemString(ns, "__builtins__", py.EvalGetBuiltins());
    char *full = malloc(strlen(code) + strlen(arg_hex) + 64);
    if (!full) {
        py.DecRef(ns);
        return;
    }
    sprintf(full, "arg = bytes.fromhex('%s').decode('utf-8', 'surrogateescape')\n%s", arg_hex, code);
    PyObj *r = py.RunStringFlags(full, PY_FILE_INPUT, ns, ns, NULL);
    free(full);
    if (!r) {
        py.ErrPrint();
        snprintf(out, size, "the loader's own Python code failed (its traceback is on stderr)");
    } else {
        py.DecRef(r);
        PyObj *res = py.DictGetItemString(ns, "result");
        const char *text = res ? py.UnicodeAsUTF8AndSize(res, NULL) : NULL;
        if (text) snprintf(out, size, "%s", text);
    }
    py.DecRef(ns);
}

static void to_hex(const char *text, char *out, size_t size) {
    size_t j = 0;
    for (const unsigned char *p = (const unsigned char *)text; *p && j + 3 < size; p++, j += 2)
        sprintf(out + j, "%02x", *p);
    out[j] = '\0';
}

/* Python code: the recorded sys.path (path= lines of the config, after $PYTHONPATH) replaces the default. */
static const char SET_PATH[] =
    "import os, sys\n"
    "paths = [ln[5:].rstrip('\\n') for ln in open(arg, encoding='utf-8') if ln.startswith('path=')]\n"
    "extra = [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]\n"
    "if paths:\n"
    "    sys.path[:] = extra + paths\n"
    "result = ''\n";

/* Python code: is numpy importable? */
static const char CHECK_NUMPY[] =
    "import sys\n"
    "try:\n"
    "    import numpy\n"
    "    result = ''\n"
    "except Exception as exc:\n"
    "    result = (f'Python {sys.version.split()[0]} ({arg}) cannot import numpy, which the model needs '\n"
    "              f'({type(exc).__name__}: {exc}); sys.path is {sys.path}')\n";

/* Python code: import the model's module the way pythonfmu does; the traceback's last line if it fails. */
static const char CHECK_MODEL[] =
    "import importlib, sys, traceback\n"
    "name = open(arg + '/slavemodule.txt', encoding='utf-8').readline().strip()\n"
    "if arg not in sys.path:\n"
    "    sys.path.insert(0, arg)\n"
    "try:\n"
    "    importlib.import_module(name)\n"
    "    result = ''\n"
    "except BaseException as exc:\n"
    "    last = traceback.format_exception_only(type(exc), exc)[-1].strip()\n"
    "    result = f'importing the model {name} from {arg} failed: {last}'\n";

/* Start (or adopt) the interpreter; 1 on success, else python_error says why. Called with `lock` held. */
static int start_python(const char *resources) {
    if (python_ready) return 1;
    if (python_error[0]) return 0;
    void *scope = RTLD_DEFAULT;
    int (*initialized)(void) = (int (*)(void))dlsym(scope, "Py_IsInitialized");
    if (initialized && initialized()) { /* a Python host: its interpreter and its sys.path */
        if (!resolve_api(scope, "of the host process")) return 0;
        python_ready = 1;
        return 1;
    }
    char config[PATH_MAX + 64], recorded[PATH_MAX], home[PATH_MAX], minimum[32], chosen[PATH_MAX];
    snprintf(config, sizeof config, "%s/%s", resources, CONFIG_NAME);
    if (!is_file(config)) {
        snprintf(python_error, sizeof python_error, "the FMU has no %s in its resources (%s)", CONFIG_NAME,
                 resources);
        return 0;
    }
    config_value(config, "libpython", recorded, sizeof recorded);
    config_value(config, "home", home, sizeof home);
    config_value(config, "python_min", minimum, sizeof minimum);
    char looked[MSG_MAX / 2] = "", too_old[MSG_MAX / 4] = "";
    search_t s = {3, 10, looked, sizeof looked, too_old, sizeof too_old};
    parse_version(minimum, &s.min_major, &s.min_minor);
    int overridden = 0;
    if (!find_libpython(recorded, &s, chosen, sizeof chosen, &overridden)) {
        if (too_old[0])
            snprintf(python_error, sizeof python_error,
                     "Python version mismatch: this FMU needs CPython %d.%d or newer, and the libpython found "
                     "is older (%s)",
                     s.min_major, s.min_minor, too_old);
        else
            snprintf(python_error, sizeof python_error,
                     "no libpython found (a shared CPython %d.%d or newer is needed); looked %s: %s. Set %s to "
                     "the libpython%d.X.so.1.0 to use, or to its folder",
                     s.min_major, s.min_minor, overridden ? "only in " OVERRIDE_VAR : "at", looked, OVERRIDE_VAR,
                     s.min_major);
        return 0;
    }
    void *lib = dlopen(chosen, RTLD_NOW | RTLD_NOLOAD | RTLD_GLOBAL);
    if (!resolve_api(lib ? lib : scope, chosen)) return 0;
    int major = 0, minor = 0;
    parse_version(py.GetVersion(), &major, &minor);
    char recorded_real[PATH_MAX];
    int own_env = recorded[0] && realpath(recorded, recorded_real) && strcmp(recorded_real, chosen) == 0;
    if (!py.IsInitialized()) {
        /* The home: recorded with the libpython it belongs to, else the prefix the library lies in. A home
         * the user set (PYTHONHOME) is theirs and stays. Passed through the environment, the one setting
         * every CPython 3 reads; removed again once the interpreter has read it. */
        int set_home = 0;
        if (!getenv("PYTHONHOME")) {
            char derived[PATH_MAX];
            if (!own_env) home[0] = '\0';
            if (!home[0] && python_home(chosen, major, minor, derived, sizeof derived))
                snprintf(home, sizeof home, "%s", derived);
            if (home[0]) set_home = setenv("PYTHONHOME", home, 1) == 0;
        }
        py.InitializeEx(0); /* 0: the host's signal handlers stay the host's */
        if (set_home) unsetenv("PYTHONHOME");
        char hex[4 * PATH_MAX], out[MSG_MAX];
        if (set_home) run_python("import os\nos.environ.pop('PYTHONHOME', None)\nresult = ''\n", "", out, 8);
        if (own_env) {
            to_hex(config, hex, sizeof hex);
            run_python(SET_PATH, hex, out, sizeof out);
        }
        py.EvalSaveThread(); /* release the GIL: the wrapper takes it per call (PyGILState_Ensure) */
    }
    python_ready = 1;
    return 1;
}

int loader_start_python(const char *resources, char *why, size_t size) {
    pthread_mutex_lock(&lock);
    int ok = start_python(resources);
    if (!ok) snprintf(why, size, "%s", python_error);
    pthread_mutex_unlock(&lock);
    return ok;
}

/* The checks below take and release the GIL themselves. */
void loader_check_numpy(char *why, size_t size) {
    Dl_info info;
    char hex[4 * PATH_MAX];
    const char *lib = dladdr((void *)py.GetVersion, &info) && info.dli_fname ? info.dli_fname : "?";
    int gil = py.GILStateEnsure();
    to_hex(lib, hex, sizeof hex);
    run_python(CHECK_NUMPY, hex, why, size);
    py.GILStateRelease(gil);
}

void loader_check_model(const char *resources, char *why, size_t size) {
    char hex[4 * PATH_MAX];
    int gil = py.GILStateEnsure();
    to_hex(resources, hex, sizeof hex);
    run_python(CHECK_MODEL, hex, why, size);
    py.GILStateRelease(gil);
}
