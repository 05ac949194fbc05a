/* tiller_link.h: the device end of the tiller serial protocol, version 1
 * (docs/protocol.md), in C99 for firmware: COBS framing with a 0x00 delimiter,
 * CRC-16/CCITT-FALSE, and the device's session rules around the controller exported by
 * `tiller export --lang c` (tiller_controller.h). No allocation, no library calls.
 *
 * Feed every received byte to tl_byte(); complete frames are answered through the write
 * callback: HELLO resets the controller and is answered with the format, sizes and
 * sample time; MEASURE(k, y, r) steps it once and is answered with CONTROL(k, u); a
 * repeated k is answered from the cache without a step; RESET resets it.
 */
#ifndef TILLER_LINK_H
#define TILLER_LINK_H

#include "tiller_controller.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TL_VERSION 1
#define TL_HELLO 1
#define TL_MEASURE 3
#define TL_CONTROL 4
#define TL_RESET 5
#define TL_ERROR 6

#define TL_MAX_VALUES \
    ((TILLER_NY + TILLER_NR) > TILLER_NU ? (TILLER_NY + TILLER_NR) : TILLER_NU)
/* The largest payload either way: a MEASURE, a CONTROL, a HELLO answer or an ERROR. */
#define TL_MAX_PAYLOAD (4 + 8 * TL_MAX_VALUES + 64)
#define TL_MAX_BODY (TL_MAX_PAYLOAD + 6)
#define TL_MAX_WIRE (TL_MAX_BODY + TL_MAX_BODY / 254 + 2)

/* Writes n bytes to the host. */
typedef void (*tl_write_fn)(const unsigned char *bytes, int n);

typedef struct {
    unsigned char rx[TL_MAX_WIRE];
    int rx_len;
    int rx_overflow;
    unsigned char tx[TL_MAX_WIRE];
    unsigned char body[TL_MAX_BODY];
    unsigned int seq;
    int has_last;
    unsigned long last_k;
    tiller_real_t last_u[TILLER_NU];
    tiller_ctrl_t ctrl;
    unsigned long steps;    /* controller steps taken */
    unsigned long rejected; /* frames that failed COBS, CRC, version or length */
} tl_device_t;

/* A device at rest. */
void tl_init(tl_device_t *d);
/* One byte from the host; answers go out through `write`. */
void tl_byte(tl_device_t *d, unsigned char b, tl_write_fn write);
/* CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF): CRC("123456789") = 0x29B1. */
unsigned int tl_crc16(const unsigned char *p, int n);
/* COBS of len bytes into dst (room for len + len / 254 + 1), canonical (no empty block
 * after a full one at the end); the encoded length. */
int tl_cobs_encode(const unsigned char *src, int len, unsigned char *dst);
/* Undoes COBS in place; the decoded length, or -1 for a malformed block. */
int tl_cobs_decode(unsigned char *buf, int len);

#ifdef __cplusplus
}
#endif

#endif /* TILLER_LINK_H */
