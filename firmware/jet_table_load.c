/*
 * jet_table_load.c - encode -> (sign) -> stage -> activate (jet_table_load.h).
 */
#include "jet_table_load.h"

jet_table_status_t jet_table_load(jet_table_store_t *store, jet_scheduler_t *sched,
                                  const jet_table_info_t *info, jet_edges_t edges,
                                  uint8_t *image, size_t cap)
{
    size_t len = 0u;
    jet_table_status_t st;

    if (store == NULL || sched == NULL || info == NULL || image == NULL) {
        return JET_TABLE_E_NULL;
    }
    st = jet_table_encode(info, edges, image, cap, &len);
    if (st == JET_TABLE_OK && store->limits.require_authentication != 0u) {
        /* a store that accepts only authenticated tables: sign with the on-board key */
        st = jet_table_sign(&store->hooks.auth, store->hooks.auth.sign_key_id, image, len, cap, &len);
    }
    if (st == JET_TABLE_OK) {
        st = jet_table_stage(store, image, len); /* every rule, with the store's limits, floor and key */
    }
    if (st == JET_TABLE_OK) {
        st = jet_table_activate(store, sched);
    }
    return st;
}
