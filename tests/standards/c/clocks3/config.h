/* The Clocks test model on the shared FMI glue (contract/cfmu/c/cfmu_glue.h):
 * FMI 3.0 Scheduled Execution only. MODEL_GUID is given by the build
 * (tests/standards/fmus.py). */
#ifndef CLOCKS_CONFIG_H
#define CLOCKS_CONFIG_H

typedef struct { double time; int count; } model_t;

#define MODEL_NAME "Clocks"
#define MODEL_TOKEN MODEL_GUID
#define MODEL_MSG 128
#define MODEL_INTERFACES CFMU_SE

#endif
