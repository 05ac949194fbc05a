/* Bare-metal start-up for the Cortex-M4F of QEMU's mps2-an386: the vector table, the
 * reset handler (data copied, bss zeroed, the FPU enabled before any floating-point
 * instruction), and the memcpy/memset the compiler may call. No C library. */
#include <stdint.h>

extern uint32_t _etext, _sdata, _edata, _sbss, _ebss, _stack_top;
extern int main(void);

void reset_handler(void);
void default_handler(void);

/* The initial stack pointer, then reset and the fault handlers; the device uses no
 * interrupts (its UART is polled). A struct, so the stack address needs no cast to a
 * function pointer. */
struct vector_table {
    uint32_t *stack;
    void (*handlers[15])(void);
};

__attribute__((section(".vectors"), used)) static const struct vector_table vectors = {
    &_stack_top,
    {
        reset_handler,
        default_handler, /* NMI */
        default_handler, /* HardFault */
        default_handler, /* MemManage */
        default_handler, /* BusFault */
        default_handler, /* UsageFault */
        0, 0, 0, 0,
        default_handler, /* SVCall */
        default_handler, /* DebugMon */
        0,
        default_handler, /* PendSV */
        default_handler, /* SysTick */
    },
};

void default_handler(void)
{
    for (;;) {
    }
}

void reset_handler(void)
{
    uint32_t *src = &_etext, *dst = &_sdata;
    /* CPACR: full access to CP10 and CP11, the FPU. */
    volatile uint32_t *cpacr = (volatile uint32_t *)0xE000ED88u;
    *cpacr |= 0xFu << 20;
    __asm volatile("dsb\n\tisb" ::: "memory");
    while (dst < &_edata) {
        *dst++ = *src++;
    }
    for (dst = &_sbss; dst < &_ebss; dst++) {
        *dst = 0;
    }
    main();
    for (;;) {
    }
}

void *memcpy(void *d, const void *s, unsigned int n)
{
    unsigned char *dp = (unsigned char *)d;
    const unsigned char *sp = (const unsigned char *)s;
    while (n--) {
        *dp++ = *sp++;
    }
    return d;
}

void *memset(void *d, int c, unsigned int n)
{
    unsigned char *dp = (unsigned char *)d;
    while (n--) {
        *dp++ = (unsigned char)c;
    }
    return d;
}
