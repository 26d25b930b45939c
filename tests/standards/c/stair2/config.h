/* The "stair" test model on the shared FMI glue (contract/cfmu/c/cfmu_glue.h).
 * MODEL_GUID is given by the build (tests/standards/fmus.py). */
#ifndef STAIR_CONFIG_H
#define STAIR_CONFIG_H

typedef struct { double time; int counter; } model_t;

#define MODEL_NAME "stair"
#define MODEL_TOKEN MODEL_GUID
#define MODEL_MSG 128

#endif
