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
 * and optionally, each switching on a part of the standard (the model then
 * implements the model_* functions listed for it below):
 *   MODEL_NX         number of continuous states: model exchange
 *   MODEL_NZ         number of event indicators (state events; model exchange)
 *   MODEL_EVENTS     discrete states: the model's event iteration, time events
 *   MODEL_INTERFACES the interfaces offered, CFMU_CS | CFMU_ME | CFMU_SE (default
 *                    CFMU_CS, and CFMU_ME with MODEL_NX); CFMU_SE is FMI 3.0
 *                    Scheduled Execution: one model partition per input Clock
 *   MODEL_STRUCTURAL structural parameters: FMI 3.0 configuration mode (the
 *                    model accepts them while g->mode == MODE_CONFIG)
 *   MODEL_UINT64     FMI 3.0 UInt64 scalars
 *   MODEL_STRINGS    String scalars (FMI 2.0 and 3.0)
 *   MODEL_BINARIES   FMI 3.0 Binary scalars
 * and model.c implements the model_* functions below. An FMU state is a copy
 * of model_t, so strings and binaries live in fixed arrays inside it. */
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
/* MODE_STEP: step mode (co-simulation), continuous-time/event mode (model
 * exchange), clock activation mode (scheduled execution) */
enum { MODE_INSTANTIATED, MODE_INIT, MODE_STEP, MODE_TERMINATED, MODE_CONFIG };

/* the interfaces (MODEL_INTERFACES) */
#define CFMU_CS 1
#define CFMU_ME 2
#define CFMU_SE 4
#ifndef MODEL_INTERFACES
#ifdef MODEL_NX
#define MODEL_INTERFACES (CFMU_CS | CFMU_ME)
#else
#define MODEL_INTERFACES CFMU_CS
#endif
#endif
#if (MODEL_INTERFACES & CFMU_ME) && !defined(MODEL_NX)
#error "model exchange (CFMU_ME) needs MODEL_NX continuous states"
#endif
#ifndef MODEL_NZ
#define MODEL_NZ 0
#endif
#if MODEL_NZ > 0 && !defined(MODEL_EVENTS)
#error "event indicators (MODEL_NZ) need the model's event iteration (MODEL_EVENTS)"
#endif

/* what one pass of the event iteration found (FMI 2.0 fmi2EventInfo, FMI 3.0
 * fmi3UpdateDiscreteStates' outputs) */
typedef struct {
    int needed;              /* another pass is needed */
    int terminate;           /* the model ends the simulation */
    int values_changed;      /* continuous states were changed */
    int next_time_defined;   /* a time event is ahead, at next_time */
    double next_time;
} cfmu_event_info;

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
/* String (FMI 2.0 and 3.0), Binary and UInt64 (FMI 3.0) scalars: one value per value reference */
int cfmu_get_strings(cfmu_t *g, const unsigned *vr, size_t nvr, const char **values);
int cfmu_set_strings(cfmu_t *g, const unsigned *vr, size_t nvr, const char *const *values);
int cfmu_get_binaries(cfmu_t *g, const unsigned *vr, size_t nvr, size_t *sizes, const unsigned char **values);
int cfmu_set_binaries(cfmu_t *g, const unsigned *vr, size_t nvr, const size_t *sizes, const unsigned char *const *values);
int cfmu_get_uint64(cfmu_t *g, const unsigned *vr, size_t nvr, unsigned long long *values);
int cfmu_set_uint64(cfmu_t *g, const unsigned *vr, size_t nvr, const unsigned long long *values);
/* configuration mode (MODEL_STRUCTURAL), events (MODEL_EVENTS, MODEL_NZ), clock activation (CFMU_SE) */
int cfmu_enter_config(cfmu_t *g);
int cfmu_exit_config(cfmu_t *g);
int cfmu_event_update(cfmu_t *g, cfmu_event_info *info);
int cfmu_event_indicators(cfmu_t *g, double *z, size_t n);
int cfmu_activate(cfmu_t *g, unsigned clock, double t);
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
#if MODEL_INTERFACES & CFMU_CS
/* advance from t by h (h > 0: the glue refuses other steps); set g->failed when the model cannot go on, or g->terminating
 * (returning CFMU_DISCARD) when it ends the simulation before t + h */
int model_step(cfmu_t *g, double t, double h);
#endif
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
#if MODEL_NZ > 0
/* the MODEL_NZ event indicators: a state event where one changes sign */
int model_event_indicators(cfmu_t *g, double *z);
#endif
#ifdef MODEL_EVENTS
/* one pass of the event iteration at the model's time (after initialisation and
 * at every state, time or step event): update the discrete states, fill info */
int model_event_update(cfmu_t *g, cfmu_event_info *info);
#endif
#if MODEL_INTERFACES & CFMU_SE
/* run the model partition of input clock `clock`, ticking at t */
int model_activate(cfmu_t *g, unsigned clock, double t);
#endif
/* one scalar each; a string or binary stays valid until the next call on the instance */
#ifdef MODEL_UINT64
int model_get_uint64(cfmu_t *g, unsigned vr, unsigned long long *value);
int model_set_uint64(cfmu_t *g, unsigned vr, unsigned long long value);
#endif
#ifdef MODEL_STRINGS
int model_get_string(cfmu_t *g, unsigned vr, const char **value);
int model_set_string(cfmu_t *g, unsigned vr, const char *value);
#endif
#ifdef MODEL_BINARIES
int model_get_binary(cfmu_t *g, unsigned vr, const unsigned char **value, size_t *size);
int model_set_binary(cfmu_t *g, unsigned vr, const unsigned char *value, size_t size);
#endif

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
