/*
 * jet_crc32.c - CRC-32/ISO-HDLC, bit by bit.
 *
 * Why a bitwise loop and not a 256-entry table: the CRC runs only when an
 * image is staged or activated (never in the tick path), images are at most
 * a few kilobytes, and 8 shift/xor steps per byte cost well under a
 * millisecond for them on a Cortex-M4F. In exchange there is no 1 KiB table
 * in flash, no table to get wrong or to be corrupted, and the code is short
 * enough to check against the definition by eye. The shift-and-mask form
 * below has no data-dependent branch.
 */
#include "jet_crc32.h"

#define JET_CRC32_POLY 0xEDB88320u /* 0x04C11DB7 bit-reversed */

uint32_t jet_crc32_init(void)
{
    return 0xFFFFFFFFu;
}

uint32_t jet_crc32_update(uint32_t state, const uint8_t *data, size_t len)
{
    uint32_t crc = state;
    size_t i;
    unsigned bit;

    if (data == NULL) {
        return crc;
    }
    for (i = 0u; i < len; ++i) {
        crc ^= (uint32_t)data[i];
        for (bit = 0u; bit < 8u; ++bit) {
            /* mask is all ones when the low bit is set, else zero */
            uint32_t mask = 0u - (crc & 1u);
            crc = (crc >> 1) ^ (JET_CRC32_POLY & mask);
        }
    }
    return crc;
}

uint32_t jet_crc32_final(uint32_t state)
{
    return state ^ 0xFFFFFFFFu;
}

uint32_t jet_crc32(const uint8_t *data, size_t len)
{
    return jet_crc32_final(jet_crc32_update(jet_crc32_init(), data, len));
}
