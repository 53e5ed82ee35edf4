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

/**
 * @brief The state to start an incremental CRC from.
 *
 * @return 0xFFFFFFFF, the initial value.
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     O(1), no state; reentrant and ISR-safe.
 */
uint32_t jet_crc32_init(void);

/**
 * @brief Feed `len` bytes at `data` into a CRC state.
 *
 * @param[in] state  From jet_crc32_init() or a previous update.
 * @param[in] data   len bytes; NULL allowed only with len 0 (a NULL data feeds nothing).
 * @param[in] len    Bytes at data.
 * @return The new state (not yet the CRC: finish with jet_crc32_final()).
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     O(len) bit-serial (no table), no state; reentrant. Not for the tick ISR on long buffers.
 */
uint32_t jet_crc32_update(uint32_t state, const uint8_t *data, size_t len);

/**
 * @brief The CRC of everything fed into `state`.
 *
 * @param[in] state  From jet_crc32_update() (or jet_crc32_init() for no bytes).
 * @return The CRC-32/ISO-HDLC value (the final XOR applied).
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     O(1), no state; reentrant and ISR-safe.
 */
uint32_t jet_crc32_final(uint32_t state);

/**
 * @brief One-shot CRC of `len` bytes at `data`.
 *
 * @param[in] data  len bytes; NULL allowed only with len 0.
 * @param[in] len   Bytes at data.
 * @return The CRC-32/ISO-HDLC of the bytes (jet_crc32("123456789", 9) == JET_CRC32_CHECK).
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     O(len), no state; reentrant. Not for the tick ISR on long buffers.
 */
uint32_t jet_crc32(const uint8_t *data, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* JET_CRC32_H */
