/* The CMSDK APB UART0 of the MPS2 board (0x40004000), polled. */
#ifndef UART_H
#define UART_H

void uart_init(void);
void uart_write(const unsigned char *bytes, int n);
/* Blocks until a byte arrives. */
unsigned char uart_read(void);

#endif
