/* The shared FMI glue of proxops' C FMUs (after the Reference FMUs' pattern).
 *
 * Each C model gives a config.h and a model.c; the glue gives everything FMI:
 * cfmu_glue.c (version-independent: life cycle, state machine, value access
 * loops, FMU state copies and serialisation) and cfmu_fmi2.c / cfmu_fmi3.c
 * (the FMI 2.0 / 3.0 co-simulation API mapped onto it). A model's config.h
 * defines:
 *   model_t          the model's data; an FMU state is a copy of it (plain data)
 *   MODEL_NAME       short name for messages ("plant")
 *   MODEL_TOKEN      the FMI 2.0 guid / FMI 3.0 instantiationToken
 *   MODEL_MSG        room for one log message (bytes)
 *   MODEL_NX         (optional) number of continuous states: the glue then
 *                    offers model exchange too (no event indicators)
 * and model.c implements the model_* functions below. */
#ifndef CFMU_GLUE_H
#define CFMU_GLUE_H

#include <stddef.h>
#include "config.h"

/* Everything below stays inside the FMU's library: two FMUs on this glue loaded
 * in one process must never bind each other's cfmu_* / model_* (only the FMI
 * functions, declared FMI2_Export / FMI3_Export by the standard's headers, are
 * exported), whatever flags the library was compiled with. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

enum { CFMU_OK = 0, CFMU_WARNING = 1, CFMU_DISCARD = 2, CFMU_ERROR = 3, CFMU_FATAL = 4 };
enum { MODE_INSTANTIATED, MODE_INIT, MODE_STEP, MODE_TERMINATED };

typedef void (*cfmu_log_fn)(void *ctx, int status, const char *category, const char *message);

typedef struct {
    model_t m;
    char name[128];
    int logging;
    int mode;
    int failed;           /* the model is unusable after an error: only get/reset/free now */
    int outputs_dirty;    /* initialisation-mode outputs need recomputing */
    int terminating;      /* the model asked to end the simulation: model_step set it,
                           * completed its step only to model_time() and returned
                           * CFMU_DISCARD (FMI 2.0 fmi2Terminated, FMI 3.0 terminateSimulation) */
    double t_start;
    cfmu_log_fn log;
    void *log_ctx;
} cfmu_t;

/* log through the FMI callback (status CFMU_OK only when logging is on) */
void cfmu_logf(cfmu_t *g, int status, const char *fmt, ...);

/* --- the glue (cfmu_glue.c), called by cfmu_fmi2.c / cfmu_fmi3.c --- */
int cfmu_init(cfmu_t *g, const char *name, int logging, cfmu_log_fn log, void *ctx);
int cfmu_enter_init(cfmu_t *g, double t_start);
int cfmu_exit_init(cfmu_t *g);
int cfmu_do_step(cfmu_t *g, double t, double h);
int cfmu_terminate(cfmu_t *g);
int cfmu_reset(cfmu_t *g);
/* kind: 'r' Real/Float64, 'i' Integer/Int32, 'b' Boolean; n values in real[] or integer[]
 * for nvr value references (n > nvr: arrays, FMI 3.0) */
int cfmu_get(cfmu_t *g, const unsigned *vr, size_t nvr, char kind, double *real, int *integer, size_t n);
int cfmu_set(cfmu_t *g, const unsigned *vr, size_t nvr, char kind, const double *real, const int *integer, size_t n);
int cfmu_get_state(cfmu_t *g, void **state);
int cfmu_set_state(cfmu_t *g, const void *state);
void cfmu_free_state(void **state);
size_t cfmu_serialized_size(void);
int cfmu_serialize(cfmu_t *g, const void *state, unsigned char *buf, size_t size);
int cfmu_deserialize(cfmu_t *g, const unsigned char *buf, size_t size, void **state);

/* --- the model (model.c); each returns a CFMU_* status and logs its own errors --- */
/* start values; an error refuses the instantiation */
int model_defaults(cfmu_t *g);
/* end of initialisation: check parameters, set up, compute outputs at t0 */
int model_initialize(cfmu_t *g, double t0);
/* outputs asked for during initialisation (parameters stay settable) */
int model_init_outputs(cfmu_t *g, double t0);
/* advance from t by h (h > 0: the glue refuses other steps); set g->failed when the model cannot go on, or g->terminating
 * (returning CFMU_DISCARD) when it ends the simulation before t + h */
int model_step(cfmu_t *g, double t, double h);
/* the model's time (FMI 3.0 lastSuccessfulTime, FMI 2.0 fmi2LastSuccessfulTime) */
double model_time(const cfmu_t *g);
/* one value reference: at most `room` values; *count = how many it took */
int model_get(cfmu_t *g, unsigned vr, char kind, double *real, int *integer, size_t room, size_t *count);
int model_set(cfmu_t *g, unsigned vr, char kind, const double *real, const int *integer, size_t room, size_t *count);

#ifdef MODEL_NX
/* model exchange: MODEL_NX continuous states, their derivatives, the time */
int model_get_states(cfmu_t *g, double *x);
int model_set_states(cfmu_t *g, const double *x);
int model_derivatives(cfmu_t *g, double *dx);
void model_set_time(cfmu_t *g, double t);
#endif

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
