/*
 * fmi2_instance.h - what the three parts of the FMI 2.0 glue share: the
 * instance, its modes, and the helpers every FMI function uses (logging,
 * admitting a call in a mode, evaluating the model).
 *
 *   fmi2_common.c          functions of both interfaces: instantiation,
 *                          initialization, getters and setters, logging;
 *   fmi2_model_exchange.c  Model Exchange only: modes, time, states;
 *   fmi2_co_simulation.c   Co-Simulation only: fmi2DoStep (RK4), status.
 *
 * The physics is reached only through model_api.h, so every model links
 * against these files unchanged.
 */
#ifndef FMI2_INSTANCE_H
#define FMI2_INSTANCE_H

#include <stddef.h>

#include "fmi2Functions.h"
#include "model_api.h"

typedef enum {
    MODE_INSTANTIATED = 1 << 0,
    MODE_INITIALIZATION = 1 << 1,
    MODE_EVENT = 1 << 2,            /* Model Exchange */
    MODE_CONTINUOUS_TIME = 1 << 3,  /* Model Exchange */
    MODE_STEP_COMPLETE = 1 << 4,    /* Co-Simulation */
    MODE_STEP_IN_PROGRESS = 1 << 5, /* Co-Simulation; never entered (no fmi2Pending) */
    MODE_STEP_FAILED = 1 << 6,      /* Co-Simulation: fmi2DoStep returned fmi2Discard */
    MODE_STEP_CANCELED = 1 << 7,    /* Co-Simulation; never entered (needs stepInProgress) */
    MODE_TERMINATED = 1 << 8,
    MODE_ERROR = 1 << 9
} Mode;

/* Legal modes per group of functions (FMI 2.0 ME and CS state machines).
 * An ME instance never reaches a CS-only mode and vice versa; functions of
 * one interface also check the instance type (admit_me, admit_cs). */
#define MODES_CS_STEPPED (MODE_STEP_COMPLETE | MODE_STEP_FAILED | MODE_STEP_CANCELED)
#define MODES_ANY                                                                        \
    (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS_TIME |      \
     MODES_CS_STEPPED | MODE_STEP_IN_PROGRESS | MODE_TERMINATED | MODE_ERROR)
#define MODES_GET                                                                        \
    (MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS_TIME | MODES_CS_STEPPED |        \
     MODE_TERMINATED | MODE_ERROR)
#define MODES_SET                                                                        \
    (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS_TIME |      \
     MODE_STEP_COMPLETE)
#define MODES_NOMINALS (MODE_INSTANTIATED | MODE_EVENT | MODE_CONTINUOUS_TIME | MODE_TERMINATED | MODE_ERROR)
#define MODES_SOLVING (MODE_EVENT | MODE_CONTINUOUS_TIME)
#define MODES_TERMINATE (MODES_SOLVING | MODES_CS_STEPPED)
#define MODES_INPUT_DERIVATIVES (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE)
#define MODES_OUTPUT_DERIVATIVES (MODES_CS_STEPPED | MODE_TERMINATED | MODE_ERROR)
#define MODES_STATUS                                                                     \
    (MODE_STEP_COMPLETE | MODE_STEP_IN_PROGRESS | MODE_STEP_FAILED | MODE_TERMINATED)
/* fmi2GetFMUstate, SetFMUstate, FreeFMUstate and the serialization: every
 * state but stepInProgress (FMI 2.0 ME and CS state machines). */
#define MODES_FMU_STATE (MODES_ANY & ~(unsigned int)MODE_STEP_IN_PROGRESS)

/* Co-Simulation work arrays, n_states each, in Instance.work. */
enum { WORK_STEP_START, WORK_SUBSTEP_START, WORK_STAGE_STATE, WORK_SLOPE, WORK_SUM, N_WORK };

/* A copy of an instance's state (fmi2GetFMUstate), fmi2_common.c. */
typedef struct SavedState SavedState;

typedef struct {
    fmi2CallbackFunctions cb; /* a copy: the importer's struct may not outlive the call */
    char *name;
    fmi2Type type;    /* fmi2ModelExchange or fmi2CoSimulation */
    Mode mode;
    fmi2Boolean log_calls;
    fmi2Real time;    /* ME: last fmi2SetTime; CS: end of the last completed step */
    fmi2Real *r;      /* all real variables, indexed by value reference */
    fmi2Real *work;   /* N_WORK arrays of n_states reals for fmi2DoStep */
    int stale;        /* inputs/states/parameters changed since the last model_compute */
    void *data;       /* model_info.data_size bytes of the model's own (zeroed), or NULL */
    SavedState *states; /* the FMU states this instance made and has not freed, a list */
} Instance;

/* Logging (fmi2_common.c). */
fmi2Status fail(Instance *inst, const char *fn, const char *fmt, ...);
fmi2Status discard(Instance *inst, const char *fn, const char *fmt, ...);

/* The state machine: admit a call only in the given modes, and for
 * admit_me / admit_cs only for an instance of that interface. */
const char *mode_name(Mode mode);
int admit(Instance *inst, const char *fn, unsigned int modes);
int admit_me(Instance *inst, const char *fn, unsigned int modes);
int admit_cs(Instance *inst, const char *fn, unsigned int modes);

/* A call that only moves the instance to mode `next`, once `admit_call` (admit,
 * admit_me or admit_cs) has admitted it in `modes`. */
typedef int (*AdmitCall)(Instance *inst, const char *fn, unsigned int modes);
fmi2Status enter_mode(fmi2Component c, const char *fn, AdmitCall admit_call,
                      unsigned int modes, Mode next);

/* Argument checks. */
int check_values(Instance *inst, const char *fn, const void *values, size_t n);
int check_state_count(Instance *inst, const char *fn, const void *array, size_t n,
                      size_t expected, const char *what);

/* Model evaluation and the continuous states. */
fmi2Status refresh(Instance *inst, const char *fn);
void get_states(const Instance *inst, fmi2Real x[]);
void set_states(Instance *inst, const fmi2Real x[]);
void get_derivatives(const Instance *inst, fmi2Real dx[]);

#endif /* FMI2_INSTANCE_H */
