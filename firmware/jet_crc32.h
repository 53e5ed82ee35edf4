/*
 * jet_crc32.h - CRC-32/ISO-HDLC, the CRC of table images.
 *
 * The same CRC as zlib's crc32() and Python's zlib.crc32(): reflected
 * polynomial 0xEDB88320, initial value and final XOR 0xFFFFFFFF.
 * Check value: jet_crc32("123456789", 9) == 0xCBF43926.
 *
 * Incremental use:
 *     uint32_t c = jet_crc32_init();
 *     c = jet_crc32_update(c, part1, n1);
 *     c = jet_crc32_update(c, part2, n2);
 *     crc = jet_crc32_final(c);
 * gives the same as jet_crc32() over the concatenation.
 */
#ifndef JET_CRC32_H
#define JET_CRC32_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define JET_CRC32_CHECK 0xCBF43926u /* CRC of the ASCII bytes "123456789" */

uint32_t jet_crc32_init(void);
/* Feed `len` bytes at `data` (NULL is allowed only with len 0). */
uint32_t jet_crc32_update(uint32_t state, const uint8_t *data, size_t len);
uint32_t jet_crc32_final(uint32_t state);
/* One-shot CRC of `len` bytes at `data`. */
uint32_t jet_crc32(const uint8_t *data, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* JET_CRC32_H */
