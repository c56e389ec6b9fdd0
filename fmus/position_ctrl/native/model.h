/* The position controller's state, as fmus/position_ctrl/model.py keeps it; the functions
 * are those of fmus/common/native/model_interface.h. */
#ifndef HELI_POSITION_MODEL_H
#define HELI_POSITION_MODEL_H

#include "blocks.h"
#include "model_interface.h"

struct Model {
    Parameters p;
    MODEL_INPUTS                 /* travel, travel_ref, travel_ref_dot */
    double pitch_cmd;            /* p^ of the last sample */
    double u_rc;                 /* uRC of the last sample */
    int has_t_prev;              /* Python: t_prev is not None */
    double t_prev;
    RobustCompensator compensator;
    FilteredDerivative rate;
    SecondOrderLag prefilter;
};

#endif
