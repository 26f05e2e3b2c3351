/* Cortex-M4F memory map of the MPS2 AN386 board (QEMU `mps2-an386`): code memory at 0x0 (the
   vector table must sit there), SRAM at 0x2000_0000. Only 512 KiB / 128 KiB are claimed, the
   budget of an STM32F4-class part. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 512K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}

ENTRY(Reset);
EXTERN(VECTORS);

SECTIONS
{
  /* Initial stack pointer, then reset and the 14 system exception vectors. */
  .vector_table ORIGIN(FLASH) :
  {
    LONG(ORIGIN(RAM) + LENGTH(RAM));
    KEEP(*(.vector_table.exceptions));
  } > FLASH

  .text : { *(.text .text.*); } > FLASH

  .rodata : ALIGN(4) { *(.rodata .rodata.*); . = ALIGN(4); } > FLASH

  .ARM.exidx : { *(.ARM.exidx .ARM.exidx.*); } > FLASH

  .data : ALIGN(4)
  {
    __sdata = .;
    *(.data .data.*);
    . = ALIGN(4);
    __edata = .;
  } > RAM AT > FLASH
  __sidata = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(4)
  {
    __sbss = .;
    *(.bss .bss.*);
    *(COMMON);
    . = ALIGN(4);
    __ebss = .;
  } > RAM

  __stack_top = ORIGIN(RAM) + LENGTH(RAM);
}
