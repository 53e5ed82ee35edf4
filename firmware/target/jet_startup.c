/*
 * jet_startup.c - vector table and reset handler for the Cortex-M4F of the
 * MPS2-AN386 board (run under qemu-system-arm -M mps2-an386).
 *
 * Written for jetshape; not derived from any toolchain or vendor sample.
 *
 * Reset sequence (jet_target_reset):
 *   1. enable the FPU (CPACR: full access to CP10 and CP11) - first, before
 *      any code that may touch a floating-point register; with
 *      -mfloat-abi=hard the compiler may use them anywhere, even in memcpy;
 *   2. copy .data from its load address in code memory to SRAM;
 *   3. zero .bss;
 *   4. run static constructors (newlib's __libc_init_array; none in C, but
 *      a program may use __attribute__((constructor))), then call main();
 *   5. exit(main's status): newlib flushes stdio and calls _exit, which
 *      ends the program through semihosting with that status
 *      (jet_target_syscalls.c, jet_semihost.c).
 *
 * Faults do not hang: they print which fault through semihosting and exit
 * with status 128 + exception number, so a crashed test fails at once
 * instead of running into the CTest timeout.
 */
#include <stdint.h>
#include <stdlib.h>

#include "jet_semihost.h"

int main(void);
void __libc_init_array(void); /* newlib: runs .preinit_array, _init, .init_array */

/* Symbols of the linker script (mps2_an386.ld). */
extern uint32_t jet_ld_stack_top[];
extern uint32_t jet_ld_data_load[];
extern uint32_t jet_ld_data_start[];
extern uint32_t jet_ld_data_end[];
extern uint32_t jet_ld_bss_start[];
extern uint32_t jet_ld_bss_end[];

typedef void (*jet_target_handler_t)(void);

/* ARMv7-M vector table: initial SP, then the 15 system exceptions (some
 * reserved), then the device interrupts (QEMU models 32 on AN385/AN386). */
#define JET_TARGET_SYSTEM_VECTORS 15u
#define JET_TARGET_IRQ_VECTORS 32u

typedef struct {
    uint32_t *initial_sp;
    jet_target_handler_t system[JET_TARGET_SYSTEM_VECTORS];
    jet_target_handler_t irq[JET_TARGET_IRQ_VECTORS];
} jet_target_vectors_t;

/* Coprocessor Access Control Register (System Control Block). */
#define JET_SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)
#define JET_CPACR_CP10_CP11_FULL (0xFu << 20)
/* Interrupt Control and State Register: VECTACTIVE in bits 8:0. */
#define JET_SCB_ICSR (*(volatile uint32_t *)0xE000ED04u)

void jet_target_reset(void) __attribute__((noreturn));
void jet_target_fault(void);
void jet_target_default_handler(void);

/* Handlers a program may replace with its own (strong) definitions. */
void jet_target_svcall_handler(void) __attribute__((weak, alias("jet_target_default_handler")));
void jet_target_pendsv_handler(void) __attribute__((weak, alias("jet_target_default_handler")));
void jet_target_systick_handler(void) __attribute__((weak, alias("jet_target_default_handler")));
void jet_target_irq_handler(void) __attribute__((weak, alias("jet_target_default_handler")));

__attribute__((section(".vectors"), used))
const jet_target_vectors_t jet_target_vectors = {
    jet_ld_stack_top,
    {
        jet_target_reset,           /*  1 Reset */
        jet_target_fault,           /*  2 NMI */
        jet_target_fault,           /*  3 HardFault */
        jet_target_fault,           /*  4 MemManage */
        jet_target_fault,           /*  5 BusFault */
        jet_target_fault,           /*  6 UsageFault */
        0, 0, 0, 0,                 /*  7-10 reserved */
        jet_target_svcall_handler,  /* 11 SVCall */
        jet_target_fault,           /* 12 DebugMonitor */
        0,                          /* 13 reserved */
        jet_target_pendsv_handler,  /* 14 PendSV */
        jet_target_systick_handler, /* 15 SysTick */
    },
    {
        jet_target_irq_handler, jet_target_irq_handler, jet_target_irq_handler,
        jet_target_irq_handler, jet_target_irq_handler, jet_target_irq_handler,
        jet_target_irq_handler, jet_target_irq_handler, jet_target_irq_handler,
        jet_target_irq_handler, jet_target_irq_handler, jet_target_irq_handler,
        jet_target_irq_handler, jet_target_irq_handler, jet_target_irq_handler,
        jet_target_irq_handler, jet_target_irq_handler, jet_target_irq_handler,
        jet_target_irq_handler, jet_target_irq_handler, jet_target_irq_handler,
        jet_target_irq_handler, jet_target_irq_handler, jet_target_irq_handler,
        jet_target_irq_handler, jet_target_irq_handler, jet_target_irq_handler,
        jet_target_irq_handler, jet_target_irq_handler, jet_target_irq_handler,
        jet_target_irq_handler, jet_target_irq_handler,
    },
};

void jet_target_reset(void)
{
    const uint32_t *src;
    uint32_t *dst;

    JET_SCB_CPACR |= JET_CPACR_CP10_CP11_FULL;
    /* The new access rights apply only after these barriers. */
    __asm__ volatile("dsb\n\tisb" ::: "memory");

    src = jet_ld_data_load;
    for (dst = jet_ld_data_start; dst < jet_ld_data_end; ++dst, ++src) {
        *dst = *src;
    }
    for (dst = jet_ld_bss_start; dst < jet_ld_bss_end; ++dst) {
        *dst = 0u;
    }

    __libc_init_array();
    exit(main());
}

/* "0123456789" digits of a small number, for the fault message. */
static void jet_startup_write_decimal(uint32_t v)
{
    char text[11];
    uint32_t n = 0u;
    uint32_t i;

    do {
        text[n++] = (char)('0' + (char)(v % 10u));
        v /= 10u;
    } while (v != 0u && n < sizeof text);
    for (i = n; i > 0u; --i) {
        jet_semihost_writec(text[i - 1u]);
    }
}

void jet_target_fault(void)
{
    const uint32_t exception = JET_SCB_ICSR & 0x1FFu;

    jet_semihost_write0("\njetshape target: unexpected exception ");
    jet_startup_write_decimal(exception);
    jet_semihost_write0(" (2 NMI, 3 HardFault, 4 MemManage, 5 BusFault, 6 UsageFault)\n");
    jet_semihost_exit((int)(128u + exception));
}

void jet_target_default_handler(void)
{
    jet_target_fault();
}
