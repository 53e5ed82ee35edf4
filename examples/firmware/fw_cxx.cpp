/*
 * fw_cxx.cpp - the generated headers and the runtime's, included from C++17
 * as a C++ flight framework includes them (host build only: CMakeLists.txt).
 * It compiles only if every header is valid C++17 under the project's
 * warnings, and fw links only if they give their functions and tables C
 * linkage (extern "C"): the table below refers to one of each, and a
 * C++-mangled name would be an undefined reference.
 */
#include "fw_board.h"
#include "jet_auth.h"
#include "jet_constants.h"
#include "jet_crc32.h"
#include "jet_edge.h"
#include "jet_lu.h"
#include "jet_newton.h"
#include "jet_pulse.h"
#include "jet_real.h"
#include "jet_resolve.h"
#include "jet_scheduler.h"
#include "jet_table.h"
#include "jet_version.h"
#include "pc1r_config.h"
#include "pc1r_resolve.h"
#include "pc1r_resolve_casadi.h"
#include "pc1r_table.h"

static_assert(PC1R_EDGE_COUNT >= 2u, "a schedule opens and closes its jets");
static_assert(sizeof(pc1r_real_t) == sizeof(double), "paper_case1_robust.toml re-solves in double");

struct fw_cxx_linkage_t {
    const jet_edges_t *edges;
    const jet_onboard_model_t_d *resolve_model; /* pc1r_resolve_solve() and the others are macros onto these two */
    decltype(&jet_onboard_solve_d) solve;
    decltype(&pc1r_rs0_residual) residual;
    decltype(&jet_table_validate) validate;
    decltype(&jet_scheduler_tick) tick;
    decltype(&jet_crc32) crc32;
    decltype(&jet_pulse_step) pulse;
    decltype(&jet_auth_equal) auth_equal;
    decltype(&jet_newton_solve) newton;
    decltype(&jet_lu_factor) lu;
    decltype(&jet_resolve_status_name) status_name;
    decltype(&fw_tick) board_tick;
};

/* extern: a const object of namespace scope would otherwise have internal linkage and be dropped */
extern const fw_cxx_linkage_t fw_cxx_linkage;
const fw_cxx_linkage_t fw_cxx_linkage = {
    &pc1r_edges,      &pc1r_resolve_model, &jet_onboard_solve_d, &pc1r_rs0_residual, &jet_table_validate,
    &jet_scheduler_tick, &jet_crc32,       &jet_pulse_step,    &jet_auth_equal,
    &jet_newton_solve, &jet_lu_factor,     &jet_resolve_status_name, &fw_tick,
};
