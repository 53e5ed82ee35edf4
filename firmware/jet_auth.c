/*
 * jet_auth.c - see jet_auth.h.
 */
#include "jet_auth.h"

int jet_auth_equal(const uint8_t *a, const uint8_t *b, size_t len)
{
    /* No early exit and no branch on the data: the differences are OR-ed
     * together and reduced to 0/1 arithmetically, so the time taken says
     * nothing about the first differing byte of a forged MAC. */
    uint32_t diff = 0u;
    size_t i;

    for (i = 0u; i < len; ++i) {
        diff |= (uint32_t)(a[i] ^ b[i]);
    }
    return (int)(((diff - 1u) >> 8) & 1u);
}
