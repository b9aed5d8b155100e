/* ARM MPS2 AN500 (Cortex-M7): code in ZBT SSRAM1 at 0 (the "flash" here), data in SSRAM2/3. */
MEMORY {
  FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 4M
  RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(reset_handler)
_stack_top = ORIGIN(RAM) + 64K;  /* the stack: the first 64 KiB of RAM, growing down */

SECTIONS {
  .vectors : { KEEP(*(.vectors)) } > FLASH
  .text : { *(.text*) *(.rodata*) . = ALIGN(8); } > FLASH
  .ARM.exidx : { *(.ARM.exidx*) } > FLASH
  .init_array : { _init_array_start = .; KEEP(*(.init_array*)) _init_array_end = .; } > FLASH
  .data : ALIGN(8) { _data_start = .; *(.data*) . = ALIGN(8); _data_end = .; } > RAM AT > FLASH
  _data_load = LOADADDR(.data);
  .bss (NOLOAD) : ALIGN(8) { _bss_start = .; *(.bss*) *(COMMON) . = ALIGN(8); _bss_end = .; } > RAM
  /DISCARD/ : { *(.ARM.attributes) }
}
