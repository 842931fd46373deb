/* QEMU mps2-an386 (Cortex-M4F): 4 MiB SSRAM1 at 0 holds the code, 4 MiB SSRAM2/3 at
   0x20000000 the data and the stack. Used only by the embedded example (docs/embedded.md);
   a real board replaces this file with its own flash and RAM. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
