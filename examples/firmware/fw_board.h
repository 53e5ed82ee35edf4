/*
 * fw_board.h - the few facts of the MPS2-AN386 board (Cortex-M4F) the
 * example firmware needs: its core clock and the SysTick registers.
 *
 * Core clock: 25 MHz. The MPS2 FPGA images clock the core at 25 MHz, and
 * QEMU's model of the board (hw/arm/mps2.c, SYSCLK_FRQ = 25000000) drives the
 * CPU clock, and so SysTick with CLKSOURCE = 1, at that rate. (Its SysTick
 * reference clock, CLKSOURCE = 0, is 1 MHz in QEMU and undocumented for the
 * board, so it is not used.) Under QEMU the wall time of a tick does not
 * matter: the SysTick interrupt, not the clock on the wall, drives the
 * scheduler.
 *
 * SysTick registers: Armv7-M Architecture Reference Manual, B3.3.
 */
#ifndef FW_BOARD_H
#define FW_BOARD_H

#include <stdint.h>

#define FW_CPU_CLOCK_HZ 25000000u

#define FW_SYST_CSR (*(volatile uint32_t *)0xE000E010u) /* control and status */
#define FW_SYST_RVR (*(volatile uint32_t *)0xE000E014u) /* reload value, 24 bits */
#define FW_SYST_CVR (*(volatile uint32_t *)0xE000E018u) /* current value */

#define FW_SYST_CSR_ENABLE (1u << 0)    /* counter on */
#define FW_SYST_CSR_TICKINT (1u << 1)   /* exception 15 when it reaches 0 */
#define FW_SYST_CSR_CLKSOURCE (1u << 2) /* 1: the core clock */
#define FW_SYST_RVR_MAX 0x00FFFFFFu

#endif /* FW_BOARD_H */
