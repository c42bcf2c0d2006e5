/*
 * fault_plant.c - a misbehaving FMI 2.0 plant for the reliability tests.
 *
 * Two unit-inertia joints, qdd = u - qd (a damped double integrator), with
 * outputs q[1], q[2], qd[1], qd[2] and inputs u[1], u[2]: the default
 * mapping of a scenario.  One fault is compiled in with -DFAULT=<name> and
 * strikes once the time (fmi2SetTime in Model Exchange, the communication
 * point in Co-Simulation) reaches FAULT_TIME:
 *
 *   FAULT_NONE              behaves: the baseline the other faults differ from
 *   FAULT_DERIVATIVE_ERROR  fmi2GetDerivatives returns fmi2Error
 *   FAULT_NAN_DERIVATIVE    der(v[1]) is NaN, status fmi2OK
 *   FAULT_NAN_OUTPUT        output q[2] is NaN, status fmi2OK (states stay finite)
 *   FAULT_DISCARD           fmi2DoStep returns fmi2Discard, every time
 *   FAULT_SEGFAULT          writes through a NULL pointer (SIGSEGV)
 *   FAULT_HANG              loops forever inside the call
 *   FAULT_FATAL             fmi2GetDerivatives / fmi2DoStep return fmi2Fatal; any call
 *                           after that aborts the process (FMI 2.0 forbids them)
 *   FAULT_EXIT              calls exit(0) inside the call
 *   FAULT_GARBAGE           writes a 1 GiB length header into every writable pipe of
 *                           the process (the isolation pipe), then behaves
 *   FAULT_SLOW              every fmi2DoStep takes 20 ms (from t = 0)
 *   FAULT_FORK              fmi2Instantiate forks a daemon that sleeps forever and writes
 *                           its pid to $FAULT_PLANT_PID_FILE (from t = 0)
 *   FAULT_CHDIR             fmi2Instantiate changes the working directory to / (from t = 0)
 *   FAULT_PICKLE            writes a framed pickle into every writable pipe of the process:
 *                           unpickled, it would create the file $FAULT_PLANT_MARKER
 *   FAULT_DAEMON            fmi2Instantiate starts a daemon the classic way (fork, setsid,
 *                           fork again): in a session of its own, keeping every descriptor,
 *                           sleeping forever, its pid in $FAULT_PLANT_PID_FILE (from t = 0);
 *                           from FAULT_TIME on every call loops forever
 *   FAULT_CLOSE_FDS         closes every descriptor from 3 up (the isolation pipe), then behaves
 *
 * A wrong GUID needs no code: the test suite writes a modelDescription.xml
 * whose GUID differs from FAULT_GUID below, and fmi2Instantiate refuses it.
 *
 * Deliberately small and permissive: it implements every fmi2 function fmpy
 * binds, but not the full FMI state machine (plant_fmu/ does that).  It is
 * test equipment, not an example.
 */
#define _POSIX_C_SOURCE 200809L /* fork, nanosleep, fcntl with -std=c99 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "fmi2Functions.h"

#define FAULT_NONE 0
#define FAULT_DERIVATIVE_ERROR 1
#define FAULT_NAN_DERIVATIVE 2
#define FAULT_NAN_OUTPUT 3
#define FAULT_DISCARD 4
#define FAULT_SEGFAULT 5
#define FAULT_HANG 6
#define FAULT_FATAL 7
#define FAULT_EXIT 8
#define FAULT_GARBAGE 9
#define FAULT_SLOW 10
#define FAULT_FORK 11
#define FAULT_CHDIR 12
#define FAULT_PICKLE 13
#define FAULT_DAEMON 14
#define FAULT_CLOSE_FDS 15

#ifndef FAULT
#define FAULT FAULT_NONE
#endif

#define FAULT_TIME 1.0
#define FAULT_GUID "{0f1e2d3c-fa17-4b1d-9e57-000000000001}"
#define CS_SUBSTEP 1e-4

/* Value references, in modelDescription.xml order. */
enum { VR_U1, VR_U2, VR_Q1, VR_Q2, VR_QD1, VR_QD2, VR_X1, VR_X2, VR_V1, VR_V2,
       VR_DX1, VR_DX2, VR_DV1, VR_DV2, VR_X0_1, VR_X0_2, N_REALS };
#define N_STATES 4

typedef struct {
    fmi2CallbackFunctions cb;
    fmi2Type type;
    fmi2Real time;
    fmi2Real last_successful_time;
    fmi2Real r[N_REALS];
    int fatal;
    int garbage_sent;
} Instance;

/* FMI 2.0: after fmi2Fatal nothing may be called; a master that does is caught here. */
#define NOT_AFTER_FATAL(c) do { if ((c) != NULL && ((Instance *)(c))->fatal) abort(); } while (0)

static void say(Instance *inst, fmi2Status status, const char *message)
{
    inst->cb.logger(inst->cb.componentEnvironment, "plant", status,
                    status == fmi2OK ? "logAll" : "logStatusError", message);
}

/* The fault strikes here, on the way into the equations. */
static int struck(const Instance *inst)
{
    return FAULT != FAULT_NONE && inst->time >= FAULT_TIME;
}

static void sleep_20ms(void)
{
    struct timespec pause = {0, 20 * 1000 * 1000};
    nanosleep(&pause, NULL);
}

/* `message` written into every writable pipe of the process (the isolation pipe among them). */
static void send_to_pipes(const unsigned char *message, size_t size)
{
    struct stat info;
    int fd;

    for (fd = 3; fd < 256; fd++) {
        int flags = fcntl(fd, F_GETFL);
        if (flags < 0 || fstat(fd, &info) != 0 || !S_ISFIFO(info.st_mode)) {
            continue;
        }
        if ((flags & O_ACCMODE) != O_RDONLY) {
            (void)!write(fd, message, size);
        }
    }
}

/* A header announcing 1 GiB in every writable pipe: what a stray write into fd N does. */
static void send_garbage(void)
{
    static const unsigned char header[4] = {0x40, 0x00, 0x00, 0x00};

    send_to_pipes(header, sizeof header);
}

/* A protocol-0 pickle calling builtins.open($FAULT_PLANT_MARKER, "w"), framed as
 * multiprocessing frames a message (a big-endian length, then the body). */
static void send_pickle(void)
{
    unsigned char message[4200];
    const char *marker = getenv("FAULT_PLANT_MARKER");
    int length;

    if (marker == NULL || strlen(marker) > 4000) {
        return;
    }
    length = snprintf((char *)message + 4, sizeof message - 4,
                      "cbuiltins\nopen\n(S'%s'\nS'w'\ntR.", marker);
    message[0] = (unsigned char)(length >> 24);
    message[1] = (unsigned char)(length >> 16);
    message[2] = (unsigned char)(length >> 8);
    message[3] = (unsigned char)length;
    send_to_pipes(message, (size_t)length + 4);
}

static void misbehave(Instance *inst)
{
    if (!struck(inst)) {
        return;
    }
    if (FAULT == FAULT_EXIT) {
        say(inst, fmi2OK, "injected fault: exit(0)");
        exit(0);
    }
    if (FAULT == FAULT_GARBAGE && !inst->garbage_sent) {
        inst->garbage_sent = 1;
        send_garbage();
    }
    if (FAULT == FAULT_PICKLE && !inst->garbage_sent) {
        inst->garbage_sent = 1;
        send_pickle();
    }
    if (FAULT == FAULT_SEGFAULT) {
        volatile int *nowhere = NULL;
        say(inst, fmi2OK, "injected fault: dereferencing NULL");
        *nowhere = 1;
    }
    if (FAULT == FAULT_CLOSE_FDS && !inst->garbage_sent) {
        int fd;
        inst->garbage_sent = 1;
        for (fd = 3; fd < 1024; fd++) {
            close(fd);
        }
    }
    if (FAULT == FAULT_HANG || FAULT == FAULT_DAEMON) {
        volatile unsigned long spin = 0;
        say(inst, fmi2OK, "injected fault: looping forever");
        for (;;) {
            spin++;
        }
    }
}

/* The pid of this process into $FAULT_PLANT_PID_FILE, if set. */
static void write_pid_file(void)
{
    const char *pid_file = getenv("FAULT_PLANT_PID_FILE");
    FILE *f = pid_file != NULL ? fopen(pid_file, "w") : NULL;

    if (f != NULL) {
        fprintf(f, "%ld\n", (long)getpid());
        fclose(f);
    }
}

/* A daemon as daemon(3) makes one, minus the closing of descriptors: fork, setsid, fork. */
static void start_daemon(void)
{
    pid_t first = fork();

    if (first != 0) {
        if (first > 0) {
            (void)waitpid(first, NULL, 0);
        }
        return;
    }
    (void)setsid();
    if (fork() == 0) {
        write_pid_file();
        for (;;) {
            pause();
        }
    }
    _exit(0);
}

static void compute(Instance *inst)
{
    fmi2Real *r = inst->r;

    r[VR_Q1] = r[VR_X1];
    r[VR_Q2] = r[VR_X2];
    r[VR_QD1] = r[VR_V1];
    r[VR_QD2] = r[VR_V2];
    r[VR_DX1] = r[VR_V1];
    r[VR_DX2] = r[VR_V2];
    r[VR_DV1] = r[VR_U1] - r[VR_V1];
    r[VR_DV2] = r[VR_U2] - r[VR_V2];
    if (FAULT == FAULT_NAN_DERIVATIVE && struck(inst)) {
        r[VR_DV1] = NAN;
    }
    if (FAULT == FAULT_NAN_OUTPUT && struck(inst)) {
        r[VR_Q2] = NAN;
    }
}

/* ------------------------------------------------------------ common */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[])
{
    (void)c, (void)on, (void)n, (void)cat;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging)
{
    Instance *inst;
    char message[256];

    (void)resources, (void)visible, (void)logging;
    if (cb == NULL || cb->logger == NULL || cb->allocateMemory == NULL) {
        return NULL;
    }
    if (guid == NULL || strcmp(guid, FAULT_GUID) != 0) {
        snprintf(message, sizeof message, "fmi2Instantiate: wrong GUID %s, expected %s",
                 guid != NULL ? guid : "(NULL)", FAULT_GUID);
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError", message);
        return NULL;
    }
    inst = (Instance *)cb->allocateMemory(1, sizeof(Instance));
    if (inst == NULL) {
        return NULL;
    }
    inst->cb = *cb;
    inst->type = type;
    inst->r[VR_X0_1] = 0.5;
    inst->r[VR_X0_2] = -0.5;
    if (FAULT == FAULT_CHDIR) {
        (void)!chdir("/");
    }
    if (FAULT == FAULT_DAEMON) {
        start_daemon();
    }
    if (FAULT == FAULT_FORK && fork() == 0) {
        write_pid_file();
        for (;;) {
            pause();
        }
    }
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    NOT_AFTER_FATAL(c);
    if (inst != NULL) {
        inst->cb.freeMemory(inst);
    }
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stopDefined, fmi2Real stop)
{
    Instance *inst = (Instance *)c;

    (void)tolDefined, (void)tol, (void)stopDefined, (void)stop;
    inst->time = start;
    inst->last_successful_time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    inst->r[VR_X1] = inst->r[VR_X0_1];
    inst->r[VR_X2] = inst->r[VR_X0_2];
    compute(inst);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { NOT_AFTER_FATAL(c); return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Instance *inst = (Instance *)c;
    size_t i;

    NOT_AFTER_FATAL(c);
    misbehave(inst);
    compute(inst);
    for (i = 0; i < n; i++) {
        if (vr[i] >= N_REALS) {
            return fmi2Error;
        }
        v[i] = inst->r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[])
{
    Instance *inst = (Instance *)c;
    size_t i;

    NOT_AFTER_FATAL(c);
    for (i = 0; i < n; i++) {
        if (vr[i] >= N_REALS) {
            return fmi2Error;
        }
        inst->r[vr[i]] = v[i];
    }
    return fmi2OK;
}

#define NO_VARIABLES(fn, type, constness)                                                  \
    fmi2Status fn(fmi2Component c, const fmi2ValueReference vr[], size_t n,               \
                  constness type v[])                                                       \
    {                                                                                       \
        (void)c, (void)vr, (void)v;                                                         \
        return n == 0 ? fmi2OK : fmi2Error;                                                 \
    }
NO_VARIABLES(fmi2GetInteger, fmi2Integer, )
NO_VARIABLES(fmi2GetBoolean, fmi2Boolean, )
NO_VARIABLES(fmi2GetString, fmi2String, )
NO_VARIABLES(fmi2SetInteger, fmi2Integer, const)
NO_VARIABLES(fmi2SetBoolean, fmi2Boolean, const)
NO_VARIABLES(fmi2SetString, fmi2String, const)

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c, (void)s; return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)c, (void)s; return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c, (void)s; return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n)
{
    (void)c, (void)s, (void)n;
    return fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n)
{
    (void)c, (void)s, (void)b, (void)n;
    return fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s)
{
    (void)c, (void)b, (void)n, (void)s;
    return fmi2Error;
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference k[], size_t nk,
                                        const fmi2Real dk[], fmi2Real du[])
{
    (void)c, (void)u, (void)nu, (void)k, (void)nk, (void)dk, (void)du;
    return fmi2Error;
}

/* ---------------------------------------------------- model exchange */

fmi2Status fmi2EnterEventMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info)
{
    (void)c;
    memset(info, 0, sizeof *info);
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSet, fmi2Boolean *event,
                                       fmi2Boolean *stop)
{
    (void)c, (void)noSet;
    *event = fmi2False;
    *stop = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    ((Instance *)c)->time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    Instance *inst = (Instance *)c;

    if (nx != N_STATES) {
        return fmi2Error;
    }
    memcpy(&inst->r[VR_X1], x, N_STATES * sizeof x[0]);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx)
{
    Instance *inst = (Instance *)c;
    char message[128];

    if (nx != N_STATES) {
        return fmi2Error;
    }
    NOT_AFTER_FATAL(c);
    misbehave(inst);
    if (FAULT == FAULT_FATAL && struck(inst)) {
        say(inst, fmi2Fatal, "fmi2GetDerivatives: injected fatal error");
        inst->fatal = 1;
        return fmi2Fatal;
    }
    if (FAULT == FAULT_DERIVATIVE_ERROR && struck(inst)) {
        snprintf(message, sizeof message,
                 "fmi2GetDerivatives: injected fault at t = %.6g", inst->time);
        say(inst, fmi2Error, message);
        return fmi2Error;
    }
    compute(inst);
    memcpy(dx, &inst->r[VR_DX1], N_STATES * sizeof dx[0]);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz)
{
    (void)c, (void)z;
    return nz == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    Instance *inst = (Instance *)c;

    if (nx != N_STATES) {
        return fmi2Error;
    }
    memcpy(x, &inst->r[VR_X1], N_STATES * sizeof x[0]);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    size_t i;

    (void)c;
    for (i = 0; i < nx; i++) {
        x[i] = 1.0;
    }
    return fmi2OK;
}

/* ------------------------------------------------------ co-simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[])
{
    (void)c, (void)vr, (void)n, (void)order, (void)v;
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[])
{
    (void)c, (void)vr, (void)n, (void)order, (void)v;
    return fmi2Error;
}

/* Forward Euler on fixed substeps: the test needs a CS plant, not an accurate one. */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    Instance *inst = (Instance *)c;
    fmi2Real end = t + h;
    char message[128];

    (void)noSetPrior;
    NOT_AFTER_FATAL(c);
    if (FAULT == FAULT_SLOW) {
        sleep_20ms();
    }
    inst->time = t;
    misbehave(inst);
    if (FAULT == FAULT_FATAL && struck(inst)) {
        say(inst, fmi2Fatal, "fmi2DoStep: injected fatal error");
        inst->fatal = 1;
        return fmi2Fatal;
    }
    if (FAULT == FAULT_DISCARD && struck(inst)) {
        snprintf(message, sizeof message, "fmi2DoStep: injected discard at t = %.6g", t);
        say(inst, fmi2Discard, message);
        inst->last_successful_time = t;
        return fmi2Discard;
    }
    while (inst->time < end - 1e-12) {
        fmi2Real step = fmin(CS_SUBSTEP, end - inst->time);
        compute(inst);
        inst->r[VR_X1] += step * inst->r[VR_DX1];
        inst->r[VR_X2] += step * inst->r[VR_DX2];
        inst->r[VR_V1] += step * inst->r[VR_DV1];
        inst->r[VR_V2] += step * inst->r[VR_DV2];
        inst->time += step;
    }
    inst->time = end;
    inst->last_successful_time = end;
    compute(inst);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v)
{
    (void)c, (void)s, (void)v;
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v)
{
    if (s != fmi2LastSuccessfulTime) {
        return fmi2Discard;
    }
    *v = ((Instance *)c)->last_successful_time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v)
{
    (void)c, (void)s, (void)v;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v)
{
    if (s != fmi2Terminated) {
        return fmi2Discard;
    }
    (void)c;
    *v = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v)
{
    (void)c, (void)s, (void)v;
    return fmi2Discard;
}
