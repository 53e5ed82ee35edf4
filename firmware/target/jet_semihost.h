/*
 * jet_semihost.h - ARM semihosting for the bare-metal target (Cortex-M).
 *
 * Semihosting lets a program on the target ask the debugger or emulator
 * (here: qemu-system-arm -semihosting-config enable=on,target=native) to do
 * I/O for it. On M-profile the request is `bkpt 0xAB` with the operation in
 * r0 and its argument in r1; the result comes back in r0. Only the few
 * operations the tests and the example firmware need are wrapped:
 *
 *   SYS_WRITEC (0x03)        one character to the host console
 *   SYS_WRITE0 (0x04)        a NUL-terminated string to the host console
 *   SYS_EXIT (0x18)          end the program (AArch32: reason code only)
 *   SYS_EXIT_EXTENDED (0x20) end the program with an exit status
 *
 * Without a semihosting host attached, `bkpt` halts or faults the core: these
 * functions are for emulation and debugging, never for flight builds.
 */
#ifndef JET_SEMIHOST_H
#define JET_SEMIHOST_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Write one character / a NUL-terminated string to the host console. */
void jet_semihost_writec(char c);
void jet_semihost_write0(const char *s);

/* Write len bytes (NUL bytes included) to the host console. */
void jet_semihost_write(const char *buf, size_t len);

/*
 * End the program; the host (QEMU) exits with `status`. 0 is reported as a
 * normal application exit; any other value through SYS_EXIT_EXTENDED, so
 * QEMU's own exit status is `status` (values outside 1..255 become 255, so a
 * failure never wraps to 0). If the host lacks SYS_EXIT_EXTENDED, a non-zero
 * status falls back to a run-time-error SYS_EXIT, which QEMU reports as 1.
 */
void jet_semihost_exit(int status) __attribute__((noreturn));

#ifdef __cplusplus
}
#endif

#endif /* JET_SEMIHOST_H */
