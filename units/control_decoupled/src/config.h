/* The decoupled law's configuration of the shared FMI glue (contract/cfmu/c/cfmu_glue.h). */
#ifndef DECOUPLED_CONFIG_H
#define DECOUPLED_CONFIG_H

#include "layout.h"
#include "token.h"

/* Everything that is FMU state (copied by get/set FMU state). */
typedef struct {
    double real[N_REAL];
    double x[X_SIZE]; /* CasADi law state: the post-capture flag */
    int phase;        /* input: 0 approach (A), 1 capture, 2 post-capture (B) */
    int tc_valid;     /* input: the navigation has a target-relative fix (true unconnected) */
    double time;
} model_t;

#define MODEL_NAME "control_decoupled"
#define MODEL_TOKEN INSTANTIATION_TOKEN
#define MODEL_MSG 1024

#endif
