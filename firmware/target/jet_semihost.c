/*
 * jet_semihost.c - ARM semihosting calls (see jet_semihost.h).
 *
 * Written for jetshape from the Arm semihosting specification (operation
 * numbers and reason codes); no toolchain or vendor sample code.
 */
#include <stdint.h>

#include "jet_semihost.h"

#define JET_SEMIHOST_SYS_WRITEC 0x03u
#define JET_SEMIHOST_SYS_WRITE0 0x04u
#define JET_SEMIHOST_SYS_EXIT 0x18u
#define JET_SEMIHOST_SYS_EXIT_EXTENDED 0x20u

/* Reason codes of SYS_EXIT (Arm semihosting, "ADP_Stopped_*"). */
#define JET_SEMIHOST_ADP_STOPPED_APPLICATION_EXIT 0x20026u
#define JET_SEMIHOST_ADP_STOPPED_RUN_TIME_ERROR 0x20023u

/* Characters gathered per SYS_WRITE0 call: one trap per chunk, not per byte. */
#define JET_SEMIHOST_WRITE_CHUNK 64u

/* One semihosting request: r0 = operation, r1 = argument; returns r0. */
static uint32_t jet_semihost_call(uint32_t op, uintptr_t arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register uintptr_t r1 __asm__("r1") = arg;

    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void jet_semihost_writec(char c)
{
    (void)jet_semihost_call(JET_SEMIHOST_SYS_WRITEC, (uintptr_t)&c);
}

void jet_semihost_write0(const char *s)
{
    if (s != NULL) {
        (void)jet_semihost_call(JET_SEMIHOST_SYS_WRITE0, (uintptr_t)s);
    }
}

void jet_semihost_write(const char *buf, size_t len)
{
    char chunk[JET_SEMIHOST_WRITE_CHUNK + 1u];
    size_t used = 0u;
    size_t i;

    if (buf == NULL) {
        return;
    }
    for (i = 0u; i < len; ++i) {
        if (buf[i] == '\0') {
            /* SYS_WRITE0 would stop at it: flush, then send it on its own. */
            chunk[used] = '\0';
            jet_semihost_write0(chunk);
            used = 0u;
            jet_semihost_writec('\0');
            continue;
        }
        chunk[used++] = buf[i];
        if (used == JET_SEMIHOST_WRITE_CHUNK) {
            chunk[used] = '\0';
            jet_semihost_write0(chunk);
            used = 0u;
        }
    }
    if (used > 0u) {
        chunk[used] = '\0';
        jet_semihost_write0(chunk);
    }
}

void jet_semihost_exit(int status)
{
    /* AArch32 SYS_EXIT_EXTENDED takes a block {reason, subcode}. */
    static volatile uint32_t block[2];

    if (status == 0) {
        (void)jet_semihost_call(JET_SEMIHOST_SYS_EXIT, JET_SEMIHOST_ADP_STOPPED_APPLICATION_EXIT);
    } else {
        block[0] = JET_SEMIHOST_ADP_STOPPED_APPLICATION_EXIT;
        block[1] = (status > 0 && status <= 255) ? (uint32_t)status : 255u;
        (void)jet_semihost_call(JET_SEMIHOST_SYS_EXIT_EXTENDED, (uintptr_t)block);
        /* Still here: the host does not know SYS_EXIT_EXTENDED. */
        (void)jet_semihost_call(JET_SEMIHOST_SYS_EXIT, JET_SEMIHOST_ADP_STOPPED_RUN_TIME_ERROR);
    }
    for (;;) {
        /* No host took the exit: stop here rather than run on. */
    }
}
