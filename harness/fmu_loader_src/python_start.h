/*
 * The Python side of the project's FMU loaders (python_start.c), shared by fmi2_loader.c and fmi3_loader.c.
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef CFSIM_PYTHON_START_H
#define CFSIM_PYTHON_START_H

#include <stddef.h>

#define LOADER_MSG_MAX 8192

/* The folder the loader library was loaded from (the FMU's binaries/<platform>); 0 if unknown. */
int loader_own_dir(char *out, size_t size);
/* The FMU's resources folder: from the host's resource location (FMI 2.0 file: URI, FMI 3.0 path), else
 * beside binaries/. */
void loader_resources_dir(const char *location, const char *binaries, char *out, size_t size);
/* Find, load and start Python (once per process); 0 and the reason in why if it cannot be. */
int loader_start_python(const char *resources, char *why, size_t size);
/* After loader_start_python: "" if numpy imports, else the sentence saying why not. */
void loader_check_numpy(char *why, size_t size);
/* After loader_start_python: "" if the model's module imports, else the traceback's last line. */
void loader_check_model(const char *resources, char *why, size_t size);
/* msg with every '%' doubled, for loggers that take a printf format (FMI 2.0). */
void loader_escape_percent(const char *msg, char *out, size_t size);

#endif
