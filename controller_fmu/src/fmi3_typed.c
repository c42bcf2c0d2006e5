/*
 * fmi3_typed.c - the controller FMUs' Int32 and Boolean variables under FMI
 * 3.0 (the numbered choices nussbaum, anti_windup, discretization; the
 * switches deployment, external_reference), forwarded to the FMI 2.0 glue's
 * fmi2GetInteger ... fmi2SetBoolean, which check value references, types,
 * modes and causality.  The plant's FMI 3.0 layer (plant_fmu/src/fmi3_common.c,
 * fmi3_glue.h) does the rest; compiled with FMI3_TYPED_INT32_BOOLEAN defined it
 * leaves these four functions to this file (its plants have no such variables).
 *
 * FMI 3.0's fmi3Boolean is a bool and fmi3Int32 an int32_t, FMI 2.0's are
 * ints: each value is converted on its own, one call per value reference
 * (an empty request is forwarded once, so a call in the wrong mode fails alike).
 */
#include "fmi3_glue.h"

/* Admit a typed request: an instance, one value per value reference, a value array. */
static Instance3 *enter_typed(fmi3Instance instance, const char *fn, size_t nvr,
                              const void *values, size_t n_values)
{
    Instance3 *inst = enter3(instance, fn);

    if (inst == NULL || !check_sizes3(inst, nvr, n_values)) {
        return NULL;
    }
    if (nvr > 0 && values == NULL) {
        fail3(inst, "value array is NULL but its length is %lu", (unsigned long)n_values);
        return NULL;
    }
    return inst;
}

/* The start of an access: the request admitted (else fmi3Error), an empty one forwarded. */
#define TYPED_BEGIN(fn, call2, type2)                                                      \
    Instance3 *inst = enter_typed(instance, fn, nvr, values, nValues);                     \
    type2 value = 0;                                                                       \
    size_t i;                                                                              \
                                                                                           \
    if (inst == NULL) {                                                                    \
        return fmi3Error;                                                                  \
    }                                                                                      \
    if (nvr == 0) {                                                                        \
        return status3(call2(inst->inner, vr, 0, &value));                                 \
    }

/* One getter: fmi2Get<type2> per value reference, each value converted by `to3`. */
#define TYPED_GET(name, type3, get2, type2, to3)                                           \
    fmi3Status fmi3Get##name(fmi3Instance instance, const fmi3ValueReference vr[],         \
                             size_t nvr, type3 values[], size_t nValues)                   \
    {                                                                                      \
        TYPED_BEGIN("fmi3Get" #name, get2, type2)                                          \
        for (i = 0; i < nvr; i++) {                                                        \
            fmi2Status status = get2(inst->inner, &vr[i], 1, &value);                      \
            if (status > fmi2Warning) {                                                    \
                return status3(status);                                                    \
            }                                                                              \
            values[i] = to3(value);                                                        \
        }                                                                                  \
        return fmi3OK;                                                                     \
    }

/* One setter: each value converted by `to2`, then fmi2Set<type2> per value reference. */
#define TYPED_SET(name, type3, set2, type2, to2)                                           \
    fmi3Status fmi3Set##name(fmi3Instance instance, const fmi3ValueReference vr[],         \
                             size_t nvr, const type3 values[], size_t nValues)             \
    {                                                                                      \
        TYPED_BEGIN("fmi3Set" #name, set2, type2)                                          \
        for (i = 0; i < nvr; i++) {                                                        \
            fmi2Status status;                                                             \
            value = to2(values[i]);                                                        \
            status = set2(inst->inner, &vr[i], 1, &value);                                 \
            if (status > fmi2Warning) {                                                    \
                return status3(status);                                                    \
            }                                                                              \
        }                                                                                  \
        return fmi3OK;                                                                     \
    }

#define INT32_OF(x) ((fmi3Int32)(x))
#define INTEGER_OF(x) ((fmi2Integer)(x))
#define BOOL3_OF(x) ((x) ? fmi3True : fmi3False)
#define BOOL2_OF(x) ((x) ? fmi2True : fmi2False)

TYPED_GET(Int32, fmi3Int32, fmi2GetInteger, fmi2Integer, INT32_OF)
TYPED_SET(Int32, fmi3Int32, fmi2SetInteger, fmi2Integer, INTEGER_OF)
TYPED_GET(Boolean, fmi3Boolean, fmi2GetBoolean, fmi2Boolean, BOOL3_OF)
TYPED_SET(Boolean, fmi3Boolean, fmi2SetBoolean, fmi2Boolean, BOOL2_OF)
