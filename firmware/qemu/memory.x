/* QEMU mps2-an386 (ARM MPS2 FPGA image AN386: Cortex-M4 with FPU), memory map per ARM DAI 0386 and QEMU's
 * hw/arm/mps2.c: 4 MiB ZBT SSRAM1 at 0x0000_0000 holds the code (the "flash" here), 4 MiB SSRAM2/3 at
 * 0x2000_0000 holds data and the stack. The firmware budget (firmware/budget.toml) is far smaller than either
 * region and is checked separately by firmware/check-budget.py. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
