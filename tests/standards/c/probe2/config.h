/* The "probe" test model on the shared FMI glue (contract/cfmu/c/cfmu_glue.h).
 * MODEL_GUID is given by the build (tests/standards/fmus.py). */
#ifndef PROBE_CONFIG_H
#define PROBE_CONFIG_H

enum { N_REAL = 4, N_INTEGER = 10, N_BOOLEAN = 5 };

typedef struct { double r[N_REAL]; int i[N_INTEGER]; int b[N_BOOLEAN]; double time; } model_t;

#define MODEL_NAME "probe"
#define MODEL_TOKEN MODEL_GUID
#define MODEL_MSG 128

#endif
