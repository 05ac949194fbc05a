/* QEMU's mps2-an386 (Cortex-M4F on the MPS2 board): code in ZBT SSRAM1 at 0 (4 MB), data
 * in ZBT SSRAM2/3 at 0x20000000 (4 MB); the vector table at 0 (VTOR's reset value). */
MEMORY
{
    CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    DATA (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(reset_handler)

SECTIONS
{
    .text :
    {
        KEEP(*(.vectors))
        *(.text*)
        *(.rodata*)
        . = ALIGN(4);
        _etext = .;
    } > CODE

    .data : AT(_etext)
    {
        _sdata = .;
        *(.data*)
        . = ALIGN(4);
        _edata = .;
    } > DATA

    .bss (NOLOAD) :
    {
        _sbss = .;
        *(.bss*)
        *(COMMON)
        . = ALIGN(4);
        _ebss = .;
    } > DATA

    _stack_top = ORIGIN(DATA) + LENGTH(DATA);

    /DISCARD/ : { *(.ARM.exidx*) *(.ARM.extab*) }
}
