/*
 * fuzz_store.c - libFuzzer harness: each input is one sequence of table-store
 * and scheduler calls (fuzz/store_sequence.h), checked against the model of
 * what may fire. A violation prints it and aborts (a finding).
 *
 * Built and run by fuzz/run with jet_table_store.c compiled with
 * JET_TABLE_FAULT_INJECTION (the sequences cut the power at chosen writes).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "store_sequence.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char why[200];

    if (store_sequence_run(data, size, why, sizeof why) != 0) {
        (void)fprintf(stderr, "fuzz_store: %s\n", why);
        abort();
    }
    return 0;
}
