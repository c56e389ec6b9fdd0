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
    double time;            /* model exchange: the time the importer set (CS: t + h) */
    int contact[2];         /* model exchange: elevation, pitch free (0) or resting
                               against the upper (1) or lower (-1) stop */
};

#endif
