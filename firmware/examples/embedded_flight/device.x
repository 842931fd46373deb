/* The interrupt handlers of the example's board (QEMU mps2-an386), for cortex-m-rt's `device`
   feature (its link.x includes this file). None: every one of the board's 32 interrupt vectors
   is DefaultHandler (`board::__INTERRUPTS`); the example enables no interrupt. A real board's
   device crate (PAC) provides its own device.x and __INTERRUPTS. */
