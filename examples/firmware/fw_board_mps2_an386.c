/*
 * fw_board_mps2_an386.c - the example firmware's board: the Arm MPS2 board
 * with the AN386 image (Cortex-M4F), as modelled by qemu-system-arm
 * -M mps2-an386. Ticks come from SysTick, clocked from the core clock.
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
#include <stdint.h>

#include "fw_board.h"

#define FW_CPU_CLOCK_HZ 25000000u

#define FW_SYST_CSR (*(volatile uint32_t *)0xE000E010u) /* control and status */
#define FW_SYST_RVR (*(volatile uint32_t *)0xE000E014u) /* reload value, 24 bits */
#define FW_SYST_CVR (*(volatile uint32_t *)0xE000E018u) /* current value */

#define FW_SYST_CSR_ENABLE (1u << 0)    /* counter on */
#define FW_SYST_CSR_TICKINT (1u << 1)   /* exception 15 when it reaches 0 */
#define FW_SYST_CSR_CLKSOURCE (1u << 2) /* 1: the core clock */
#define FW_SYST_RVR_MAX 0x00FFFFFFu

/* Replaces the weak default of the board support (jet_startup.c). */
void jet_target_systick_handler(void)
{
    fw_tick();
}

int fw_board_start_ticks(uint32_t rate_hz)
{
    /* A reload that does not divide the clock would drift; SysTick's reload is 24 bits. */
    if (rate_hz == 0u || FW_CPU_CLOCK_HZ % rate_hz != 0u || FW_CPU_CLOCK_HZ / rate_hz < 2u ||
        FW_CPU_CLOCK_HZ / rate_hz - 1u > FW_SYST_RVR_MAX) {
        return 1;
    }
    FW_SYST_CSR = 0u;
    FW_SYST_RVR = FW_CPU_CLOCK_HZ / rate_hz - 1u;
    FW_SYST_CVR = 0u; /* any write clears the counter */
    FW_SYST_CSR = FW_SYST_CSR_CLKSOURCE | FW_SYST_CSR_TICKINT | FW_SYST_CSR_ENABLE;
    return 0;
}

void fw_board_wait(void)
{
    __asm__ volatile("wfi" ::: "memory");
}

void fw_board_stop_ticks(void)
{
    FW_SYST_CSR = 0u;
}
