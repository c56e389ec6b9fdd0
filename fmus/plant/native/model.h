/* The helicopter plant's state, as fmus/plant/model.py keeps it; the functions are those
 * of fmus/common/native/model_interface.h. */
#ifndef HELI_PLANT_MODEL_H
#define HELI_PLANT_MODEL_H

#include "model_interface.h"

/* State x = [xi, xi', p, p', psi, psi'] (elevation, pitch, travel and their rates). */
struct Model {
    Parameters p;
    MODEL_INPUTS            /* Vf, Vb: relative to the quiescent voltage */
    double x[6];
};

#endif
