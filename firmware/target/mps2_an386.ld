/*
 * mps2_an386.ld - memory layout for the Arm MPS2 board with the AN386 FPGA
 * image (Cortex-M4F), as modelled by qemu-system-arm -M mps2-an386.
 *
 *   0x00000000 .. 0x003FFFFF  ZBT SSRAM1, 4 MiB: vector table, code, rodata,
 *                             and the load image of .data
 *   0x20000000 .. 0x203FFFFF  ZBT SSRAM2&3, 4 MiB: .data, .bss, heap, stack
 *
 * (QEMU hw/arm/mps2.c; QEMU always maps the low 16 KiB to SSRAM1, as if the
 * board's zbt_boot_ctrl were 0.) The core fetches its initial stack pointer
 * and reset vector from address 0, where .vectors is placed.
 * Written for jetshape.
 */
MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  SRAM (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(jet_target_reset)

/* The stack sits at the top of SRAM; the heap fills what is left below it. */
jet_ld_stack_size = 256K;

SECTIONS
{
  .text :
  {
    KEEP(*(.vectors))
    *(.text .text.*)
    *(.rodata .rodata.*)
    KEEP(*(.init))
    KEEP(*(.fini))
    . = ALIGN(4);
  } > CODE

  /* Unwind tables libgcc and newlib may carry. */
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > CODE

  /* Constructor/destructor arrays (empty in C; kept so newlib links). */
  .init_array :
  {
    PROVIDE_HIDDEN(__preinit_array_start = .);
    KEEP(*(.preinit_array))
    PROVIDE_HIDDEN(__preinit_array_end = .);
    PROVIDE_HIDDEN(__init_array_start = .);
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    PROVIDE_HIDDEN(__init_array_end = .);
    PROVIDE_HIDDEN(__fini_array_start = .);
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array))
    PROVIDE_HIDDEN(__fini_array_end = .);
    . = ALIGN(4);
  } > CODE

  .data : ALIGN(4)
  {
    jet_ld_data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    jet_ld_data_end = .;
  } > SRAM AT > CODE
  jet_ld_data_load = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(4)
  {
    jet_ld_bss_start = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    jet_ld_bss_end = .;
  } > SRAM

  /* Heap and stack are no sections, only bounds: nothing is loaded there. */
  jet_ld_heap_start = ALIGN(jet_ld_bss_end, 8);
  jet_ld_stack_top = ORIGIN(SRAM) + LENGTH(SRAM);
  jet_ld_heap_end = jet_ld_stack_top - jet_ld_stack_size;
  ASSERT(jet_ld_heap_end >= jet_ld_heap_start + 64K, "SRAM too full: less than 64 KiB of heap")

  /DISCARD/ : { *(.note.GNU-stack) }
}
