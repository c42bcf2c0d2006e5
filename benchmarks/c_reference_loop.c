/*
 * c_reference_loop.c - the sampled closed loop written as one C program: the
 * floor the master's compiled loop is measured against
 * (benchmarks/closed_loop_in_c.py builds and runs it).
 *
 * It loads a co-simulation FMU's shared library (dlopen), instantiates and
 * initialises it, then runs the same loop as the master's compiled path
 * (controller_fmu/src/npid_loop.c) with nothing in between: per step
 * fmi2GetReal, npid_sample (the Nussbaum PID in C), fmi2SetReal, a results
 * row every record_every steps copied into a buffer with the |q| check, and
 * fmi2DoStep.  Everything it needs comes in a text file of whitespace-separated
 * fields written by the benchmark (the order is that of read_setup below).
 * It prints the loop's own time per step (set-up excluded) and the last row's
 * q, with all digits, so the benchmark can check both loops computed the same.
 *
 * Usage: c_reference_loop SETUP_FILE
 */
#define _POSIX_C_SOURCE 200809L /* clock_gettime under -std=c99 */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "npid_sampler.h"

typedef void *Component;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*allocate)(size_t, size_t);
    void (*free_memory)(void *);
    void *step_finished;
    void *environment;
} Callbacks; /* fmi2CallbackFunctions */

typedef Component (*Instantiate)(const char *, int, const char *, const char *,
                                 const Callbacks *, int, int);
typedef int (*SetupExperiment)(Component, int, double, double, int, double);
typedef int (*ComponentCall)(Component);
typedef int (*RealAccess)(Component, const unsigned int *, size_t, double *);
typedef int (*DoStep)(Component, double, double, int);

static void logger(void *env, const char *name, int status, const char *category,
                   const char *message, ...)
{
    va_list args;

    (void)env;
    va_start(args, message);
    fprintf(stderr, "%s [%s, %d]: ", name, category, status);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static void *need(void *library, const char *name)
{
    void *f = dlsym(library, name);
    if (f == NULL) {
        fprintf(stderr, "c_reference_loop: no %s in the FMU's library\n", name);
        exit(2);
    }
    return f;
}

static double *read_doubles(FILE *in, int count)
{
    double *v = calloc((size_t)(count > 0 ? count : 1), sizeof(double));
    int i;

    for (i = 0; i < count; i++) {
        if (fscanf(in, "%lf", &v[i]) != 1) {
            fprintf(stderr, "c_reference_loop: the set-up file ends early\n");
            exit(2);
        }
    }
    return v;
}

static unsigned int *read_refs(FILE *in, int count)
{
    unsigned int *v = calloc((size_t)(count > 0 ? count : 1), sizeof(unsigned int));
    int i;

    for (i = 0; i < count; i++) {
        if (fscanf(in, "%u", &v[i]) != 1) {
            fprintf(stderr, "c_reference_loop: the set-up file ends early\n");
            exit(2);
        }
    }
    return v;
}

static int read_int(FILE *in)
{
    int v;
    if (fscanf(in, "%d", &v) != 1) {
        fprintf(stderr, "c_reference_loop: the set-up file ends early\n");
        exit(2);
    }
    return v;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    char library_path[4096], guid[512], resources[4096];
    FILE *in;
    void *library;
    Callbacks callbacks = {logger, calloc, free, NULL, NULL};
    Component c;
    NpidSampler s;
    int n_par, n_y, n, nodes, substeps, record_every, columns, i, j;
    long steps, k, recorded = 0;
    unsigned int *vr_par, *vr_y, *vr_u;
    double *par, *y, *u, *xi, *rows, h, step, max_abs_q, started, seconds;

    if (argc != 2 || (in = fopen(argv[1], "r")) == NULL) {
        fprintf(stderr, "usage: c_reference_loop SETUP_FILE\n");
        return 2;
    }
    if (fscanf(in, "%4095s %511s %4095s", library_path, guid, resources) != 3) {
        fprintf(stderr, "c_reference_loop: bad set-up file\n");
        return 2;
    }
    /* the plant: parameters, outputs, inputs */
    n_par = read_int(in);
    vr_par = read_refs(in, n_par);
    par = read_doubles(in, n_par);
    n_y = read_int(in);
    vr_y = read_refs(in, n_y);
    n = read_int(in);
    vr_u = read_refs(in, n);
    /* the loop */
    h = read_doubles(in, 1)[0];
    substeps = read_int(in);
    steps = (long)read_int(in);
    record_every = read_int(in);
    max_abs_q = read_doubles(in, 1)[0];
    /* the controller (NpidParameters in field order, then the sampler's limits and xi) */
    memset(&s, 0, sizeof s);
    s.p.joints = n;
    nodes = s.p.nodes = read_int(in);
    s.p.nussbaum = read_int(in);
    s.p.gamma = read_doubles(in, 1)[0];
    s.p.k_delta = read_doubles(in, 1)[0];
    s.p.alpha = read_doubles(in, 1)[0];
    s.p.adaptation_gain = read_doubles(in, 1)[0];
    s.p.sigma = read_doubles(in, 1)[0];
    s.p.centres = read_doubles(in, nodes);
    s.p.width = read_doubles(in, 1)[0];
    s.p.amplitude = read_doubles(in, n);
    s.p.omega = read_doubles(in, n);
    s.p.phase = read_doubles(in, n);
    s.p.offset = read_doubles(in, n);
    s.p.zeta_dead_zone = read_doubles(in, 1)[0];
    s.io.period = h;
    s.io.max_abs_u = read_doubles(in, 1)[0];
    s.io.max_zeta = read_doubles(in, 1)[0];
    s.io.delay = read_int(in);
    s.io.advance = 1;
    xi = read_doubles(in, n + nodes + 1);
    fclose(in);

    y = calloc((size_t)n_y, sizeof(double));
    u = calloc((size_t)n, sizeof(double));
    s.io.q = y;
    s.io.qd = y + n;
    s.io.u_out = u;
    s.io.u_held = calloc((size_t)n, sizeof(double));
    s.io.xi = xi;
    s.io.dxi = calloc((size_t)(n + nodes + 1), sizeof(double));
    s.io.terms = calloc((size_t)NPID_TERMS(n), sizeof(double));
    s.scratch = calloc((size_t)NPID_SCRATCH(n, nodes), sizeof(double));
    s.io.measured = y;
    s.io.n_measured = n_y;
    columns = 1 + NPID_TERMS(n) + n_y;
    rows = calloc((size_t)((steps / record_every + 2) * columns), sizeof(double));

    library = dlopen(library_path, RTLD_NOW | RTLD_LOCAL);
    if (library == NULL) {
        fprintf(stderr, "c_reference_loop: %s\n", dlerror());
        return 2;
    }
    {
        Instantiate instantiate = (Instantiate)need(library, "fmi2Instantiate");
        SetupExperiment setup = (SetupExperiment)need(library, "fmi2SetupExperiment");
        ComponentCall enter = (ComponentCall)need(library, "fmi2EnterInitializationMode");
        ComponentCall leave = (ComponentCall)need(library, "fmi2ExitInitializationMode");
        RealAccess set_real = (RealAccess)need(library, "fmi2SetReal");
        RealAccess get_real = (RealAccess)need(library, "fmi2GetReal");
        DoStep do_step = (DoStep)need(library, "fmi2DoStep");

        c = instantiate("plant", 1 /* fmi2CoSimulation */, guid, resources, &callbacks, 0, 0);
        if (c == NULL || (n_par && set_real(c, vr_par, (size_t)n_par, par) > 1) ||
            setup(c, 0, 0.0, 0.0, 0, 0.0) > 1 || enter(c) > 1 || leave(c) > 1) {
            fprintf(stderr, "c_reference_loop: the FMU did not initialise\n");
            return 1;
        }
        step = h / substeps;
        started = now();
        for (k = 0; k <= steps; k++) {
            double t = (double)k * h;
            int code;
            if (get_real(c, vr_y, (size_t)n_y, y) > 1) {
                fprintf(stderr, "c_reference_loop: fmi2GetReal failed\n");
                return 1;
            }
            if (k == steps) {
                s.io.advance = 0;
            }
            code = npid_sample(&s, t);
            if (set_real(c, vr_u, (size_t)n, u) > 1) {
                fprintf(stderr, "c_reference_loop: fmi2SetReal failed\n");
                return 1;
            }
            if (k % record_every == 0) {
                double *row = rows + recorded * columns;
                row[0] = t;
                memcpy(row + 1, s.io.terms, sizeof(double) * (size_t)NPID_TERMS(n));
                memcpy(row + 1 + NPID_TERMS(n), y, sizeof(double) * (size_t)n_y);
                recorded++;
                for (i = 0; i < n; i++) {
                    if (!(fabs(y[i]) <= max_abs_q)) {
                        code = -1;
                    }
                }
            }
            if (code != NPID_OK) {
                fprintf(stderr, "c_reference_loop: a limit stopped the run at t = %g\n", t);
                return 1;
            }
            if (k == steps) {
                break;
            }
            for (j = 0; j < substeps; j++) {
                if (do_step(c, t + (double)j * step, step, 1) > 1) {
                    fprintf(stderr, "c_reference_loop: fmi2DoStep failed\n");
                    return 1;
                }
            }
        }
        seconds = now() - started;
    }
    printf("seconds %.9f\nsteps %ld\nlast_q", seconds, steps + 1);
    for (i = 0; i < n; i++) {
        printf(" %.17g", rows[(recorded - 1) * columns + 1 + NPID_TERMS(n) + i]);
    }
    printf("\n");
    return 0;
}
