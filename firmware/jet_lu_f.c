/* jet_lu_f.c - jet_lu.c built in float (jet_real.h). */
#define JET_REAL_FLOAT 1
#include "jet_lu.c"
