/* The attitude controller's state, as fmus/attitude_ctrl/model.py keeps it; the functions
 * are those of fmus/common/native/model_interface.h. */
#ifndef HELI_ATTITUDE_MODEL_H
#define HELI_ATTITUDE_MODEL_H

#include "blocks.h"
#include "model_interface.h"

/* One tracking channel: nominal PD law plus robust compensator (eqs. 11, 12). */
typedef struct {
    double b_nom, k1, k2;
    RobustCompensator compensator;
    FilteredDerivative rate;
} Channel;

/* evaluate()'s result for the inputs as set (Python: _current). */
typedef struct {
    double vf, vb, rc_e, rc_p, e_e, e_p;
} Current;

struct Model {
    Parameters p;
    MODEL_INPUTS      /* elevation, pitch, elevation_ref(_dot), pitch_ref(_dot) */
    double dt_next;   /* time from the last sample to the next one */
    int has_current;  /* Python: _current is not None */
    Current current;
    Channel elevation_channel, pitch_channel;
};

#endif
