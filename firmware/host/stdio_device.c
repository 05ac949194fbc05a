/* A host build of the firmware's protocol and exported controller: a device on stdin and
 * stdout, for testing the C protocol code without a board (the tests put it behind a
 * pseudo-terminal and run `tiller hil` against it). */
#include <stdio.h>

#include "tiller_link.h"

static void out(const unsigned char *bytes, int n)
{
    fwrite(bytes, 1, (size_t)n, stdout);
    fflush(stdout);
}

int main(void)
{
    static tl_device_t dev;
    int c;
    tl_init(&dev);
    while ((c = getchar()) != EOF) {
        tl_byte(&dev, (unsigned char)c, out);
    }
    return 0;
}
