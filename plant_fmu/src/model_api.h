/*
 * model_api.h - the model-independent contract between a model and the
 * FMI 2.0 glue (fmi2_glue.c).
 *
 * A model keeps all of its real variables in one array r[], indexed by
 * value reference (0 .. n_reals-1).  It describes each variable once in a
 * table so the glue can check value references and causality without
 * knowing anything about the physics.  The glue never interprets values;
 * the model never sees FMI modes, callbacks or memory management.
 */
#ifndef MODEL_API_H
#define MODEL_API_H

#include <stddef.h>

typedef enum {
    CAUSALITY_PARAMETER,
    CAUSALITY_INPUT,
    CAUSALITY_OUTPUT,
    CAUSALITY_LOCAL
} ModelCausality;

typedef enum {
    VARIABILITY_FIXED,
    VARIABILITY_TUNABLE,
    VARIABILITY_DISCRETE,
    VARIABILITY_CONTINUOUS
} ModelVariability;

typedef struct {
    const char *name; /* FMI name, used in log messages */
    ModelCausality causality;
    ModelVariability variability;
} ModelRealVariable;

typedef struct {
    const char *model_identifier;
    const char *guid;                   /* must equal modelDescription.xml */
    size_t n_reals;                     /* valid value references: 0 .. n_reals-1 */
    const ModelRealVariable *reals;     /* indexed by value reference */
    size_t n_states;                    /* continuous states, in ModelStructure order */
    const unsigned int *state_vrs;      /* value reference of state i */
    const unsigned int *derivative_vrs; /* value reference of der(state i) */
    size_t n_event_indicators;
} ModelInfo;

/* The one description of the model linked into the FMU. */
extern const ModelInfo model_info;

/* Write the start value of every variable (parameters, inputs, ...). */
void model_set_defaults(double *r);

/* Set the continuous states from their initial-value parameters. */
void model_initialize(double *r);

/*
 * Compute outputs and state derivatives from states, inputs and parameters.
 * Returns NULL on success, otherwise a static message saying why the
 * equations could not be evaluated.
 */
const char *model_compute(double *r);

#endif /* MODEL_API_H */
