/* The tiller device firmware: the exported controller behind the protocol of
 * docs/protocol.md on UART0, byte by byte. */
#include "tiller_link.h"
#include "uart.h"

static tl_device_t dev;

int main(void)
{
    uart_init();
    tl_init(&dev);
    for (;;) {
        tl_byte(&dev, uart_read(), uart_write);
    }
}
