/* The BouncingBall test model on the shared FMI glue (contract/cfmu/c/cfmu_glue.h):
 * model exchange only, 2 continuous states, 1 event indicator, its own event
 * iteration. MODEL_GUID is given by the build (tests/standards/fmus.py). */
#ifndef BALL_CONFIG_H
#define BALL_CONFIG_H

typedef struct {
    double time, h, v, g, e, v_min, t_kick, dv_kick;
    int bounces, kicks, on_ground, kick_armed;
} model_t;

#define MODEL_NAME "BouncingBall"
#define MODEL_TOKEN MODEL_GUID
#define MODEL_MSG 128
#define MODEL_INTERFACES CFMU_ME   /* model exchange only */
#define MODEL_NX 2
#define MODEL_NZ 1
#define MODEL_EVENTS

#endif
