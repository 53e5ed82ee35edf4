/* jet_newton_f.c - jet_newton.c built in float (jet_real.h). */
#define JET_REAL_FLOAT 1
#include "jet_newton.c"
