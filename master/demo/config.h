/* The demo models' configuration of the shared FMI glue (contract/cfmu/c/cfmu_glue.h).
 * DEMO_GUID and DEMO_GAIN are given by the build (master/demo/__init__.py). */
#ifndef DEMO_CONFIG_H
#define DEMO_CONFIG_H

enum { VR_K = 0, VR_X0, VR_U, VR_Y, VR_T, VR_FAIL_AT, VR_NAN_AT, VR_CRASH_AT, VR_X, VR_DER_X,
       VR_FATAL_AT, N_REALS };

typedef struct {
    double r[N_REALS];
    double time;
} model_t;

#define MODEL_NAME "demo"
#define MODEL_TOKEN DEMO_GUID
#define MODEL_MSG 256
#define MODEL_NX 1   /* x (decay; the gain has it too, unused): model exchange as well */

#endif
