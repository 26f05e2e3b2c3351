/* Minimal Cortex-M4F memory map (512 KiB flash, 128 KiB SRAM; an STM32F4-class part). */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 512K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}

ENTRY(Reset);
EXTERN(RESET_VECTOR);

SECTIONS
{
  /* Initial stack pointer and reset vector: the two words a Cortex-M core needs to boot. */
  .vector_table ORIGIN(FLASH) :
  {
    LONG(ORIGIN(RAM) + LENGTH(RAM));
    KEEP(*(.vector_table.reset));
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
}
