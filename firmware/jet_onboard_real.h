/*
 * jet_onboard_real.h - jet_onboard.h's declarations in one precision:
 * included by jet_onboard.h twice, with JET_ONBOARD_REAL double and the
 * names' suffix _d, then float and _f. Not for direct inclusion (no guard,
 * on purpose).
 */
#if !defined(JET_ONBOARD_REAL) || !defined(JET_ONBOARD_NAME)
#error "jet_onboard_real.h is included by jet_onboard.h only"
#endif

/* CasADi's generated function: (arg, res, iw, w, mem); the re-solver passes no work arrays. */
typedef int (*JET_ONBOARD_NAME(onboard_function_t))(const JET_ONBOARD_REAL **arg, JET_ONBOARD_REAL **res,
                                                    int32_t *iw, JET_ONBOARD_REAL *w, int mem);

/* One switch structure: its square system's CasADi functions, sizes, and its transitions. */
typedef struct {
    JET_ONBOARD_NAME(onboard_function_t) residual;          /* F(z, p) */
    JET_ONBOARD_NAME(onboard_function_t) residual_jacobian; /* F and dF/dz (column-major), one call */
    JET_ONBOARD_NAME(onboard_function_t) check;             /* h(z): the structure holds while every h > 0 */
    uint8_t n_z;
    uint8_t n_x;     /* Solution unknowns: the first n_x of z */
    uint8_t n_check;
    uint8_t n_transitions;
    uint16_t first_transition; /* its transitions: model transition[first_transition ..] */
} JET_ONBOARD_NAME(onboard_structure_t);

/*
 * A spec's re-solver, fixed at generation (the generated <prefix>_resolve.c).
 * Start table: the envelope ([onboard]) cut into `cells` per axis (one axis
 * per flexible mode, then the move; row-major, the move last); cell c has
 * the starts cell_first[c] .. cell_first[c + 1] - 1, each a root z at its
 * anchor p with its sensitivity dz/dp, stored in `start` as the row
 * p[n_p], z[n_z], dz_dp[n_z][n_p] (entries past its structure's n_z are 0).
 */
typedef struct {
    uint32_t n_flex;         /* frequency scales: one per flexible mode */
    uint32_t n_p;            /* parameters: omega of each constrained mode, then the rigid target */
    uint32_t n_z;            /* the largest square system's unknowns, <= JET_RESOLVE_MAX_N */
    uint32_t n_structures;
    uint32_t cells;          /* start-table cells per axis */
    uint32_t max_iterations; /* Newton iterations per sub-step */
    uint32_t substeps;       /* from a start's anchor to the new parameters, >= 1 */
    const JET_ONBOARD_NAME(onboard_structure_t) *structure;
    const jet_onboard_transition_t *transition;
    const JET_ONBOARD_REAL *start;    /* one row per start, layout above */
    const uint8_t *start_structure;   /* per start, its structure */
    const uint16_t *cell_first;       /* cells^(n_flex + 1) + 1 entries */
    const JET_ONBOARD_REAL *omega_nominal; /* n_p - 1: nominal omega of each constrained mode */
    const uint8_t *mode_of;                /* n_p - 1: which flexible mode each is */
    const JET_ONBOARD_REAL *freq_lo;       /* n_flex: the envelope */
    const JET_ONBOARD_REAL *freq_hi;
    JET_ONBOARD_REAL target_nominal;
    JET_ONBOARD_REAL disp_lo;
    JET_ONBOARD_REAL disp_hi;
    JET_ONBOARD_REAL tolerance;     /* Newton converged: max|F| <= tolerance */
    JET_ONBOARD_REAL snap_rtol;
    JET_ONBOARD_REAL tick_rate;     /* tick_rate_hz as a real */
    JET_ONBOARD_REAL closing_shift; /* open_delay - close_delay, s (docs/quantization.md) */
    uint8_t two_sided;              /* an opening never precedes the opposite closing of its edge */
    jet_onboard_valves_t valves;
    jet_onboard_layout_t layout;    /* of the generated <prefix>_resolve_work_t */
} JET_ONBOARD_NAME(onboard_model_t);

typedef struct {
    const JET_ONBOARD_REAL *x; /* the n_x new Solution unknowns when OK: in the workspace, valid until it is used again */
    JET_ONBOARD_REAL residual; /* max-norm of the answer's last residual */
    uint32_t structure;        /* the answer's switch structure: how to read x */
    uint32_t n_x;              /* unknowns of that structure */
    uint32_t iterations;       /* Newton iterations to the answer, all sub-steps */
    uint32_t iterations_total; /* Newton iterations over every start tried */
    uint32_t solves;           /* starts tried: those of the cell */
    uint32_t cell;             /* the start-table cell the scales fall in */
    jet_table_status_t table_status; /* when E_TABLE: why the image was refused */
} JET_ONBOARD_NAME(onboard_result_t);

/*
 * New switch times for frequency scales freq_scale[i] (omega_i = scale *
 * nominal omega_i, every flexible mode) and displacement scale disp_scale
 * (rigid target = scale * nominal target). Refuses inputs that are not
 * finite (E_NOT_FINITE) or outside the envelope (E_ENVELOPE) before any
 * work. Every start of the cell is solved; the least t_f among the roots
 * that keep their structure is the answer; when none does, the status of
 * the cell's first start.
 */
jet_resolve_status_t JET_ONBOARD_NAME(onboard_solve)(const JET_ONBOARD_NAME(onboard_model_t) *model,
                                                     const JET_ONBOARD_REAL *freq_scale, JET_ONBOARD_REAL disp_scale,
                                                     void *work, JET_ONBOARD_NAME(onboard_result_t) *out);

/* Commanded tick of each of the *count transitions of x under `structure` (nearest rule,
 * docs/quantization.md): tick holds the model's most transitions; E_SIZE for a structure
 * index of n_structures or more, E_QUANTIZE for a time out of the scheduler's range. */
jet_resolve_status_t JET_ONBOARD_NAME(onboard_ticks)(const JET_ONBOARD_NAME(onboard_model_t) *model, uint32_t structure,
                                                     const JET_ONBOARD_REAL *x, int64_t *tick, uint32_t *count);

/* Edges of x under `structure`: ticks, then the valve rules (jet_resolve_build_edges); edge
 * holds the model's most transitions + 1. */
jet_resolve_status_t JET_ONBOARD_NAME(onboard_quantize)(const JET_ONBOARD_NAME(onboard_model_t) *model, uint32_t structure,
                                                        const JET_ONBOARD_REAL *x, void *work, jet_edge_t *edge,
                                                        uint32_t *count);

/*
 * Solve, quantize, encode (info's tick_rate_hz and duration_ticks are set
 * here) and validate against `limits` above `version_floor`: *image_len bytes
 * of a valid image (format v1, unauthenticated) on OK. E_TABLE (with
 * out->table_status) if it fails.
 */
jet_resolve_status_t JET_ONBOARD_NAME(onboard_image)(const JET_ONBOARD_NAME(onboard_model_t) *model,
                                                     const JET_ONBOARD_REAL *freq_scale, JET_ONBOARD_REAL disp_scale,
                                                     const jet_table_info_t *info, const jet_table_limits_t *limits,
                                                     uint32_t version_floor, void *work, uint8_t *image, size_t cap,
                                                     size_t *image_len, JET_ONBOARD_NAME(onboard_result_t) *out);

/*
 * Solve, quantize, encode, then jet_table_stage() (every rule, with the
 * store's limits, floor and key); into a store whose limits require
 * authentication the image is first signed with the store's auth hook and
 * its sign_key_id. E_TABLE (with out->table_status) if encoding, signing or
 * staging fails; the active table is unchanged.
 */
jet_resolve_status_t JET_ONBOARD_NAME(onboard_stage)(const JET_ONBOARD_NAME(onboard_model_t) *model,
                                                     jet_table_store_t *store, const JET_ONBOARD_REAL *freq_scale,
                                                     JET_ONBOARD_REAL disp_scale, const jet_table_info_t *info,
                                                     void *work, uint8_t *image, size_t cap, size_t *image_len,
                                                     JET_ONBOARD_NAME(onboard_result_t) *out);
