/*
 * store_sequence.h - random sequences of table-store and scheduler calls,
 * checked against an independent model of what may fire.
 *
 * One sequence is a byte string read as operations: stage an image (valid
 * v1 and v2 tables of several versions and shapes, invalid vectors, images
 * with a bit flipped), activate, abort-and-replace, start through the store,
 * start the scheduler directly (firmware that ignores a status), scrub,
 * check, revert, discard, recover with other limits (stricter, requiring
 * authentication, or the usual ones; with or without a reset of the
 * scheduler), corrupt a byte of the store (a slot, the commit word, the
 * staged index; a maneuver is scrubbed at once, as the scrubber would),
 * cut the power at a chosen write of the next store call, and ticks.
 *
 * The model knows which pristine table (its own copy of the edges, never
 * the store's) was last started by a jet_table_start that returned OK, and
 * checks every tick: nothing but all jets closed unless such a start is in
 * force and nothing has stopped it since, and then exactly the mask that
 * table has at that elapsed time. At every successful start the started
 * table must be one the sequence staged, identical to its pristine copy,
 * and valid under the limits in force by jet_table_validate_auth() on the
 * pristine bytes. A direct jet_scheduler_start() must never succeed.
 *
 * Used by fuzz/fuzz_store.c (libFuzzer) and host_tests/test_store_sequences.c
 * (a fixed pseudo-random set, also on the target). jet_table_store.c must be
 * compiled with JET_TABLE_FAULT_INJECTION: this file defines its fault point.
 */
#ifndef STORE_SEQUENCE_H
#define STORE_SEQUENCE_H

#include <stddef.h>
#include <stdint.h>

/* Run the sequence `ops`. 0 when every check held; otherwise 1 and a
 * description of the first violation in why[0 .. cap-1]. */
int store_sequence_run(const uint8_t *ops, size_t len, char *why, size_t cap);

#endif /* STORE_SEQUENCE_H */
