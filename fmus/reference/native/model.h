/* The mission reference's state, as fmus/reference/model.py keeps it; the functions are
 * those of fmus/common/native/model_interface.h. */
#ifndef HELI_REFERENCE_MODEL_H
#define HELI_REFERENCE_MODEL_H

#include "blocks.h"
#include "model_interface.h"

#define HOVER 0
#define SQUARE 1

struct Model {
    Parameters p;
    SecondOrderLag filter;    /* unit response, scaled per axis */
};

#endif
