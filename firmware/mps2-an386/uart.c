/* CMSDK APB UART (ARM DDI 0479): DATA at +0x00, STATE at +0x04 (bit 0 TX buffer full,
 * bit 1 RX buffer full), CTRL at +0x08 (bit 0 TX enable, bit 1 RX enable), BAUDDIV at
 * +0x10 (at least 16). QEMU connects UART0 to the host (`-serial pty`). */
#include "uart.h"

#include <stdint.h>

#define UART0 0x40004000u
#define REG(off) (*(volatile uint32_t *)(UART0 + (off)))
#define DATA REG(0x00)
#define STATE REG(0x04)
#define CTRL REG(0x08)
#define BAUDDIV REG(0x10)

void uart_init(void)
{
    BAUDDIV = 217; /* 25 MHz / 115200 (QEMU does not throttle) */
    CTRL = 0x3;    /* TX and RX enabled */
}

void uart_write(const unsigned char *bytes, int n)
{
    int i;
    for (i = 0; i < n; i++) {
        while (STATE & 0x1u) {
        }
        DATA = bytes[i];
    }
}

unsigned char uart_read(void)
{
    while (!(STATE & 0x2u)) {
    }
    return (unsigned char)(DATA & 0xFFu);
}
