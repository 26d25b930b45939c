/* The plant's configuration of the shared FMI glue (contract/cfmu/c/cfmu_glue.h). */
#ifndef PLANT_CONFIG_H
#define PLANT_CONFIG_H

#include "plant.h"

typedef plant_t model_t;
#define MODEL_NAME "plant"
#define MODEL_TOKEN PLANT_GUID
#define MODEL_MSG PLANT_MSG

#endif
