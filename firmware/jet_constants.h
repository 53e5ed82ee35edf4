/*
 * jet_constants.h - the numbers the generator and the C runtime share: the
 * table image format (docs/table-format.md), the scheduler's tick bound,
 * the table statuses and the re-solver's (docs/resolve.md).
 *
 * Generated from generator/jetshape/model/constants.py by
 *     python -m jetshape.emit.jet_constants firmware/jet_constants.h
 * Do not edit: generator/tests/test_constants.py fails when this file is
 * not what that module renders.
 */
#ifndef JET_CONSTANTS_H
#define JET_CONSTANTS_H

#ifdef __cplusplus
extern "C" {
#endif

/* Longest schedule: its last edge's tick. Elapsed times up to 2^31 - 1 are
 * read as 'now or later', so the last edge may be reached up to
 * JET_LATE_SLACK ticks late and still end the maneuver. */
#define JET_MAX_TICK 0x3FFFFFFFu
#define JET_LATE_SLACK 0x40000000u

/* Table image format */
#define JET_TABLE_MAGIC 0x4A455453u /* "JETS" */
#define JET_TABLE_FORMAT_V1 1u /* unauthenticated */
#define JET_TABLE_FORMAT_V2 2u /* authenticated: HMAC-SHA-256 */
#define JET_TABLE_FORMAT_MINOR 0u /* newest minor accepted, each major */
#define JET_TABLE_HEADER_LEN 48u
#define JET_TABLE_RECORD_LEN 8u
#define JET_TABLE_MAC_LEN 32u /* v2 only */
#define JET_TABLE_CRC_LEN 4u
#define JET_AUTH_KEY_MIN_LEN 32u /* shortest key a MAC hook may use */

/* Header field offsets (big-endian); 44 is `reserved` in v1, `key_id` in v2. */
#define JET_TABLE_OFF_MAGIC 0u
#define JET_TABLE_OFF_FORMAT_MAJOR 4u
#define JET_TABLE_OFF_FORMAT_MINOR 6u
#define JET_TABLE_OFF_HEADER_LEN 8u
#define JET_TABLE_OFF_FLAGS 10u
#define JET_TABLE_OFF_IMAGE_LEN 12u
#define JET_TABLE_OFF_SPACECRAFT_ID 16u
#define JET_TABLE_OFF_TABLE_ID 20u
#define JET_TABLE_OFF_VERSION 24u
#define JET_TABLE_OFF_THRUSTER_CONFIG_ID 28u
#define JET_TABLE_OFF_TICK_RATE_HZ 32u
#define JET_TABLE_OFF_DURATION_TICKS 36u
#define JET_TABLE_OFF_EDGE_COUNT 40u
#define JET_TABLE_OFF_RESERVED 44u
#define JET_TABLE_OFF_KEY_ID 44u

/* Default capacities of the store (jet_table.h lets a firmware override them). */
#define JET_TABLE_DEFAULT_MAX_EDGES 256u
#define JET_TABLE_DEFAULT_MAX_MASKS 32u
#define JET_TABLE_DEFAULT_MAX_PAIRS 256u /* 16 x 16: any two sides of 32 jets */
#define JET_TABLE_MAX_JETS 32u /* bits of a jet mask */

/* The table statuses in enum order, for X-macros: jet_table.h builds
 * jet_table_status_t from it, jet_table_image.c the names. (rule) meaning */
#define JET_TABLE_STATUS_LIST(X) \
    X(OK)                  /* the image is valid */ \
    X(E_NULL)              /* a pointer argument was NULL (C only) */ \
    X(E_LIMITS)            /* (0) the on-board limits themselves are invalid */ \
    X(E_TOO_SHORT)         /* (1) fewer bytes than a header and a CRC (52) */ \
    X(E_MAGIC)             /* (2) magic is not 'JETS' (0x4A455453) */ \
    X(E_FORMAT_VERSION)    /* (3) unsupported format version (major must be 1 or 2, minor 0) */ \
    X(E_HEADER_LENGTH)     /* (4) header length field is not 48 */ \
    X(E_IMAGE_LENGTH)      /* (5) image length field differs from the number of bytes received */ \
    X(E_EDGE_COUNT)        /* (6) edge count does not match the image length */ \
    X(E_CRC)               /* (7) CRC-32 of the image does not match its trailer */ \
    X(E_RESERVED)          /* (8) flags (or, in v1, the reserved field) not zero */ \
    X(E_UNAUTHENTICATED)   /* (9a) an unauthenticated (v1) image where the limits require authentication */ \
    X(E_KEY_UNKNOWN)       /* (9b) no key with the image's key id on board */ \
    X(E_MAC)               /* (9c) the HMAC-SHA-256 of the image does not match its MAC */ \
    X(E_SPACECRAFT)        /* (10) built for another spacecraft */ \
    X(E_TABLE_ID)          /* (11) built for another table */ \
    X(E_THRUSTER_CONFIG)   /* (12) built for another thruster configuration */ \
    X(E_TICK_RATE)         /* (13) built for another tick rate */ \
    X(E_VERSION_REPLAY)    /* (14) table version not newer than the version floor */ \
    X(E_NO_EDGES)          /* (15) the table has no edge */ \
    X(E_TOO_MANY_EDGES)    /* (16) more edges than the on-board maximum */ \
    X(E_DURATION)          /* (17) duration longer than the on-board maximum */ \
    X(E_TICK_ORDER)        /* (18a) edge ticks not strictly increasing */ \
    X(E_JET_INDEX)         /* (18b) a mask names a jet outside the thruster configuration */ \
    X(E_OPPOSING_JETS)     /* (18c) a mask opens both jets of a forbidden pair */ \
    X(E_MASK)              /* (18d) a mask not in the allowed set */ \
    X(E_MIN_ON)            /* (18e) a pulse shorter than the minimum on-time */ \
    X(E_MIN_OFF)           /* (18f) a gap between two pulses of one jet shorter than the minimum off-time */ \
    X(E_JETS_ON_AT_END)    /* (19) the last edge leaves a jet open */ \
    X(E_DURATION_MISMATCH) /* (20) the last edge's tick differs from the duration field */ \
    X(E_NOT_STAGED)        /* no validated table staged (activate) */ \
    X(E_BUSY)              /* the scheduler is RUNNING */ \
    X(E_CORRUPT)           /* a stored table no longer matches its CRC */ \
    X(E_NO_PREVIOUS)       /* revert with no previous table */ \
    X(E_SCHEDULER)         /* the scheduler refused the edges */ \
    X(E_BUFFER)            /* output buffer too small */ \
    X(E_PERSIST)           /* the version floor could not be read or written */ \
    X(E_NO_ACTIVE)         /* no active table (start, scrub, check_active) */ \

/* The re-solver statuses in enum order, for X-macros: jet_resolve.h builds
 * jet_resolve_status_t from it, jet_resolve.c the names. */
#define JET_RESOLVE_STATUS_LIST(X) \
    X(OK)           /* converged; times ordered and positive */ \
    X(E_NULL)       /* a pointer argument was NULL */ \
    X(E_NOT_FINITE) /* an input (scale) is NaN or infinite */ \
    X(E_ENVELOPE)   /* an input is outside the spec's [onboard] envelope */ \
    X(E_ITERATIONS) /* iteration cap of a sub-step reached */ \
    X(E_NO_DESCENT) /* line search found no step lowering the residual */ \
    X(E_SINGULAR)   /* Jacobian singular (LU pivot too small) */ \
    X(E_ORDERING)   /* switch times out of order / not positive, or active set changed */ \
    X(E_DIVERGED)   /* residual or iterate not finite during the solve */ \
    X(E_QUANTIZE)   /* ticks break a valve rule (min on/off, two switches in a tick, range) */ \
    X(E_TABLE)      /* the encoded image failed jet_table_validate (see table_status) */ \
    X(E_SIZE)       /* a size argument of the solver core is 0 or above its bound */ \

#ifdef __cplusplus
}
#endif

#endif /* JET_CONSTANTS_H */
