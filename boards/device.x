/* Interrupt handlers of mps2-an386 (boards/src/mps2_an386_device.rs): cortex-m-rt's
 * DefaultHandler unless the firmware (an RTIC application) defines one. */
PROVIDE(UART0RX = DefaultHandler);
PROVIDE(UART0TX = DefaultHandler);
PROVIDE(UART1RX = DefaultHandler);
PROVIDE(UART1TX = DefaultHandler);
PROVIDE(UART2RX = DefaultHandler);
PROVIDE(UART2TX = DefaultHandler);
PROVIDE(GPIO0 = DefaultHandler);
PROVIDE(GPIO1 = DefaultHandler);
PROVIDE(TIMER0 = DefaultHandler);
PROVIDE(TIMER1 = DefaultHandler);
PROVIDE(DUALTIMER = DefaultHandler);
PROVIDE(SPI = DefaultHandler);
PROVIDE(UARTOVF = DefaultHandler);
PROVIDE(ETHERNET = DefaultHandler);
