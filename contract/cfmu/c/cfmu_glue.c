/* FMI-version-independent part of the shared glue (see cfmu_glue.h). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "cfmu_glue.h"

#define STATE_MAGIC 0x50584f50u  /* "POXP" */
#define STATE_VERSION 1u

/* a serialised FMU state: this header, then the model_t bytes */
typedef struct {
    unsigned magic, version;
    unsigned long long size;
    char token[64];
} state_header;

int cfmu_init(cfmu_t *g, const char *name, int logging, cfmu_log_fn log, void *ctx) {
    memset(&g->m, 0, sizeof g->m);
    snprintf(g->name, sizeof g->name, "%s", name ? name : MODEL_NAME);
    g->logging = logging;
    g->mode = MODE_INSTANTIATED;
    g->failed = 0;
    g->outputs_dirty = 1;
    g->terminating = 0;
    g->t_start = 0.0;
    g->log = log;
    g->log_ctx = ctx;
    return model_defaults(g);
}

void cfmu_logf(cfmu_t *g, int status, const char *fmt, ...) {
    if (!g->log || (status == CFMU_OK && !g->logging)) return;
    char msg[MODEL_MSG + 160];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    const char *cat = status >= CFMU_ERROR ? "logStatusError" : status == CFMU_WARNING ? "logStatusWarning" : "logInfo";
    g->log(g->log_ctx, status, cat, msg);
}

int cfmu_enter_init(cfmu_t *g, double t_start) {
    if (g->mode != MODE_INSTANTIATED) {
        cfmu_logf(g, CFMU_ERROR, "EnterInitializationMode called in the wrong state");
        return CFMU_ERROR;
    }
    g->t_start = t_start;
    g->mode = MODE_INIT;
    g->outputs_dirty = 1;
    return CFMU_OK;
}

int cfmu_exit_init(cfmu_t *g) {
    if (g->mode != MODE_INIT) {
        cfmu_logf(g, CFMU_ERROR, "ExitInitializationMode called outside initialisation mode");
        return CFMU_ERROR;
    }
    int st = model_initialize(g, g->t_start);
    if (st >= CFMU_ERROR) {
        g->failed = 1;
        return st;
    }
    g->outputs_dirty = 0;
    g->mode = MODE_STEP;
    return st;
}

int cfmu_do_step(cfmu_t *g, double t, double h) {
    if (g->mode != MODE_STEP || g->failed || g->terminating) {
        cfmu_logf(g, CFMU_ERROR, "DoStep called %s", g->failed ? "after an error"
                  : g->terminating ? "after the model ended the simulation" : "outside step mode");
        return CFMU_ERROR;
    }
    if (!(h > 0.0)) {   /* FMI: the communication step size is > 0 */
        cfmu_logf(g, CFMU_ERROR, "communication step size must be > 0 (got %g s)", h);
        return CFMU_ERROR;
    }
#if MODEL_INTERFACES & CFMU_CS
    return model_step(g, t, h);
#else
    (void)t;
    cfmu_logf(g, CFMU_ERROR, MODEL_NAME " offers no co-simulation");
    return CFMU_ERROR;
#endif
}

int cfmu_terminate(cfmu_t *g) {
    g->mode = MODE_TERMINATED;
    return CFMU_OK;
}

int cfmu_reset(cfmu_t *g) {
    char name[sizeof g->name];
    memcpy(name, g->name, sizeof name);
    return cfmu_init(g, name, g->logging, g->log, g->log_ctx);
}

static int init_mode_outputs(cfmu_t *g) {
    if (g->mode != MODE_INIT || !g->outputs_dirty) return CFMU_OK;
    int st = model_init_outputs(g, g->t_start);
    if (st < CFMU_ERROR) g->outputs_dirty = 0;
    return st;
}

/* walk the value references; each takes one value (scalar) or its array's length */
static int access_values(cfmu_t *g, const unsigned *vr, size_t nvr, char kind, double *real, int *integer,
                         const double *creal, const int *cinteger, size_t n, int set) {
    size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        if (k >= n) {
            cfmu_logf(g, CFMU_ERROR, "%s value reference %u: %zu values given for %zu value references",
                      set ? "set" : "get", vr[i], n, nvr);
            return CFMU_ERROR;
        }
        size_t count = 0;
        int st = set ? model_set(g, vr[i], kind, creal ? creal + k : NULL, cinteger ? cinteger + k : NULL, n - k, &count)
                     : model_get(g, vr[i], kind, real ? real + k : NULL, integer ? integer + k : NULL, n - k, &count);
        if (st >= CFMU_ERROR) return st;
        k += count;
    }
    if (k != n) {
        cfmu_logf(g, CFMU_ERROR, "%s: %zu values given, the value references take %zu", set ? "set" : "get", n, k);
        return CFMU_ERROR;
    }
    return CFMU_OK;
}

int cfmu_get(cfmu_t *g, const unsigned *vr, size_t nvr, char kind, double *real, int *integer, size_t n) {
    int st = init_mode_outputs(g);
    if (st >= CFMU_ERROR) return st;
    return access_values(g, vr, nvr, kind, real, integer, NULL, NULL, n, 0);
}

/* the typed scalars: one value per value reference, through the model's hook
 * for that type; a type the model's config.h does not switch on has no variables */
#if defined(__GNUC__)
__attribute__((unused))   /* a model with every optional type never calls it */
#endif
static int no_variables(cfmu_t *g, const char *type, size_t nvr) {
    if (nvr == 0) return CFMU_OK;
    cfmu_logf(g, CFMU_ERROR, MODEL_NAME " has no %s variables", type);
    return CFMU_ERROR;
}

static int before_set(cfmu_t *g) {
    if (g->mode == MODE_TERMINATED) {
        cfmu_logf(g, CFMU_ERROR, "set after Terminate");
        return CFMU_ERROR;
    }
    g->outputs_dirty = 1;
    return CFMU_OK;
}

int cfmu_set(cfmu_t *g, const unsigned *vr, size_t nvr, char kind, const double *real, const int *integer, size_t n) {
    int st = before_set(g);
    if (st >= CFMU_ERROR) return st;
    return access_values(g, vr, nvr, kind, NULL, NULL, real, integer, n, 1);
}

/* `first` (init_mode_outputs for a get, before_set for a set), then `call` for each i */
#define EACH_SCALAR(first, call)                                   \
    do {                                                           \
        int st_ = (first);                                         \
        for (size_t i = 0; i < nvr && st_ < CFMU_ERROR; i++)       \
            st_ = (call);                                          \
        return st_ >= CFMU_ERROR ? st_ : CFMU_OK;                  \
    } while (0)

int cfmu_get_strings(cfmu_t *g, const unsigned *vr, size_t nvr, const char **values) {
#ifdef MODEL_STRINGS
    EACH_SCALAR(init_mode_outputs(g), model_get_string(g, vr[i], &values[i]));
#else
    (void)vr; (void)values;
    return no_variables(g, "String", nvr);
#endif
}

int cfmu_set_strings(cfmu_t *g, const unsigned *vr, size_t nvr, const char *const *values) {
#ifdef MODEL_STRINGS
    EACH_SCALAR(before_set(g), model_set_string(g, vr[i], values[i] ? values[i] : ""));
#else
    (void)vr; (void)values;
    return no_variables(g, "String", nvr);
#endif
}

int cfmu_get_binaries(cfmu_t *g, const unsigned *vr, size_t nvr, size_t *sizes, const unsigned char **values) {
#ifdef MODEL_BINARIES
    EACH_SCALAR(init_mode_outputs(g), model_get_binary(g, vr[i], &values[i], &sizes[i]));
#else
    (void)vr; (void)sizes; (void)values;
    return no_variables(g, "Binary", nvr);
#endif
}

int cfmu_set_binaries(cfmu_t *g, const unsigned *vr, size_t nvr, const size_t *sizes, const unsigned char *const *values) {
#ifdef MODEL_BINARIES
    EACH_SCALAR(before_set(g), model_set_binary(g, vr[i], values[i], sizes[i]));
#else
    (void)vr; (void)sizes; (void)values;
    return no_variables(g, "Binary", nvr);
#endif
}

int cfmu_get_uint64(cfmu_t *g, const unsigned *vr, size_t nvr, unsigned long long *values) {
#ifdef MODEL_UINT64
    EACH_SCALAR(init_mode_outputs(g), model_get_uint64(g, vr[i], &values[i]));
#else
    (void)vr; (void)values;
    return no_variables(g, "UInt64", nvr);
#endif
}

int cfmu_set_uint64(cfmu_t *g, const unsigned *vr, size_t nvr, const unsigned long long *values) {
#ifdef MODEL_UINT64
    EACH_SCALAR(before_set(g), model_set_uint64(g, vr[i], values[i]));
#else
    (void)vr; (void)values;
    return no_variables(g, "UInt64", nvr);
#endif
}

/* FMI 3.0 configuration mode, entered from the instantiated state: structural
 * parameters are set there, before initialisation */
int cfmu_enter_config(cfmu_t *g) {
#ifdef MODEL_STRUCTURAL
    if (g->mode != MODE_INSTANTIATED) {
        cfmu_logf(g, CFMU_ERROR, "EnterConfigurationMode called outside the instantiated state");
        return CFMU_ERROR;
    }
    g->mode = MODE_CONFIG;
    return CFMU_OK;
#else
    cfmu_logf(g, CFMU_ERROR, "configuration mode: " MODEL_NAME " has no structural parameters");
    return CFMU_ERROR;
#endif
}

int cfmu_exit_config(cfmu_t *g) {
    if (g->mode != MODE_CONFIG) {
        cfmu_logf(g, CFMU_ERROR, "ExitConfigurationMode called outside configuration mode");
        return CFMU_ERROR;
    }
    g->mode = MODE_INSTANTIATED;
    g->outputs_dirty = 1;
    return CFMU_OK;
}

static int steppable(cfmu_t *g, const char *what) {
    if (g->mode == MODE_STEP && !g->failed) return 1;
    cfmu_logf(g, CFMU_ERROR, "%s called %s", what, g->failed ? "after an error" : "before initialisation ended");
    return 0;
}

/* one pass of the event iteration; without discrete states nothing changes */
int cfmu_event_update(cfmu_t *g, cfmu_event_info *info) {
    memset(info, 0, sizeof *info);
#ifdef MODEL_EVENTS
    if (!steppable(g, "the event update")) return CFMU_ERROR;
    int st = model_event_update(g, info);
    if (info->terminate) g->terminating = 1;
    return st;
#else
    (void)g; (void)steppable;
    return CFMU_OK;
#endif
}

int cfmu_event_indicators(cfmu_t *g, double *z, size_t n) {
    if (n != (size_t)MODEL_NZ) {
        cfmu_logf(g, CFMU_ERROR, "%zu event indicators asked for, " MODEL_NAME " has %d", n, MODEL_NZ);
        return CFMU_ERROR;
    }
#if MODEL_NZ > 0
    return model_event_indicators(g, z);
#else
    (void)z;
    return CFMU_OK;
#endif
}

int cfmu_activate(cfmu_t *g, unsigned clock, double t) {
#if MODEL_INTERFACES & CFMU_SE
    if (!steppable(g, "ActivateModelPartition")) return CFMU_ERROR;
    int st = model_activate(g, clock, t);
    if (st >= CFMU_ERROR) g->failed = 1;
    return st;
#else
    (void)clock; (void)t;
    cfmu_logf(g, CFMU_ERROR, MODEL_NAME " offers no scheduled execution");
    return CFMU_ERROR;
#endif
}

int cfmu_get_state(cfmu_t *g, void **state) {
    if (!*state) *state = malloc(sizeof(model_t));
    if (!*state) {
        cfmu_logf(g, CFMU_ERROR, "GetFMUState: out of memory");
        return CFMU_ERROR;
    }
    memcpy(*state, &g->m, sizeof(model_t));
    return CFMU_OK;
}

int cfmu_set_state(cfmu_t *g, const void *state) {
    if (!state) {
        cfmu_logf(g, CFMU_ERROR, "SetFMUState: null state");
        return CFMU_ERROR;
    }
    memcpy(&g->m, state, sizeof(model_t));
    g->failed = 0;
    return CFMU_OK;
}

void cfmu_free_state(void **state) {
    free(*state);
    *state = NULL;
}

size_t cfmu_serialized_size(void) { return sizeof(state_header) + sizeof(model_t); }

int cfmu_serialize(cfmu_t *g, const void *state, unsigned char *buf, size_t size) {
    if (!state || size < cfmu_serialized_size()) {
        cfmu_logf(g, CFMU_ERROR, "SerializeFMUState: buffer of %zu bytes, %zu needed", size, cfmu_serialized_size());
        return CFMU_ERROR;
    }
    state_header h = {STATE_MAGIC, STATE_VERSION, sizeof(model_t), {0}};
    snprintf(h.token, sizeof h.token, "%s", MODEL_TOKEN);
    memcpy(buf, &h, sizeof h);
    memcpy(buf + sizeof h, state, sizeof(model_t));
    return CFMU_OK;
}

int cfmu_deserialize(cfmu_t *g, const unsigned char *buf, size_t size, void **state) {
    state_header h;
    if (size != cfmu_serialized_size()) {
        cfmu_logf(g, CFMU_ERROR, "DeserializeFMUState: %zu bytes, expected %zu (another %s build?)", size,
                  cfmu_serialized_size(), MODEL_NAME);
        return CFMU_ERROR;
    }
    memcpy(&h, buf, sizeof h);
    if (h.magic != STATE_MAGIC || h.version != STATE_VERSION || h.size != sizeof(model_t) ||
        strncmp(h.token, MODEL_TOKEN, sizeof h.token) != 0) {
        cfmu_logf(g, CFMU_ERROR, "DeserializeFMUState: not a state of this %s build", MODEL_NAME);
        return CFMU_ERROR;
    }
    if (!*state) *state = malloc(sizeof(model_t));
    if (!*state) return CFMU_ERROR;
    memcpy(*state, buf + sizeof h, sizeof(model_t));
    return CFMU_OK;
}
