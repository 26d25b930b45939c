/* The Arrays test model on the shared FMI glue (contract/cfmu/c/cfmu_glue.h):
 * FMI 3.0 co-simulation with a structural parameter, Float64 arrays, a String
 * and a Binary output. MODEL_GUID is given by the build (tests/standards/fmus.py). */
#ifndef ARRAYS_CONFIG_H
#define ARRAYS_CONFIG_H

#define N_MAX 16

typedef struct {
    double time, u[N_MAX];
    unsigned long long n;
    char label[32];
    unsigned char blob[N_MAX];
} model_t;

#define MODEL_NAME "Arrays"
#define MODEL_TOKEN MODEL_GUID
#define MODEL_MSG 128
#define MODEL_STRUCTURAL
#define MODEL_UINT64
#define MODEL_STRINGS
#define MODEL_BINARIES

#endif
