/*
 * fw_board.h - what the example firmware needs from its board: a periodic
 * tick interrupt and a way to wait for it. Two boards implement it:
 *
 *   fw_board_mps2_an386.c  the Arm MPS2 board with the AN386 image
 *                          (Cortex-M4F): SysTick from the core clock, wfi;
 *                          run under qemu-system-arm -M mps2-an386
 *   fw_board_host.c        a workstation: no interrupt, each wait runs one
 *                          tick at once (simulated time)
 *
 * examples/firmware/CMakeLists.txt picks the one of the build (cross or host).
 */
#ifndef FW_BOARD_H
#define FW_BOARD_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Called once per tick by the board (on the MPS2, from the SysTick interrupt). */
void fw_tick(void);

/* Start the ticks at rate_hz. 0 on success; nonzero if the board cannot make
 * that rate exactly (then no tick runs). */
int fw_board_start_ticks(uint32_t rate_hz);

/* Return after at least one more tick has run. */
void fw_board_wait(void);

void fw_board_stop_ticks(void);

#ifdef __cplusplus
}
#endif

#endif /* FW_BOARD_H */
