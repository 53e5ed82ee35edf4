/* jet_onboard_f.c - jet_onboard.c built in float (jet_real.h). */
#define JET_REAL_FLOAT 1
#include "jet_onboard.c"
