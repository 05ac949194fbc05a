/* tiller_link.c: see tiller_link.h. Byte order is little-endian on the wire whatever the
 * CPU's: values are copied to unsigned integers byte for byte (the same representation),
 * then written out by shifts. */
#include "tiller_link.h"

#include <stdint.h>

/* memcpy without the library. */
static void copy_bytes(void *dst, const void *src, unsigned int n)
{
    unsigned char *d = (unsigned char *)dst;
    const unsigned char *s = (const unsigned char *)src;
    unsigned int i;
    for (i = 0; i < n; i++) {
        d[i] = s[i];
    }
}

unsigned int tl_crc16(const unsigned char *p, int n)
{
    unsigned int crc = 0xFFFF;
    int i, b;
    for (i = 0; i < n; i++) {
        crc ^= (unsigned int)p[i] << 8;
        for (b = 0; b < 8; b++) {
            crc = (crc & 0x8000) ? ((crc << 1) ^ 0x1021) : (crc << 1);
            crc &= 0xFFFF;
        }
    }
    return crc;
}

/* A real's bits as an unsigned integer of its width: its bytes copied as they are (the
 * same representation), so the shifts below write little-endian on any CPU. */
static void put_real(unsigned char *out, tiller_real_t v)
{
    unsigned int i;
    if (sizeof(tiller_real_t) == 8) {
        uint64_t bits;
        copy_bytes(&bits, &v, 8);
        for (i = 0; i < 8; i++) {
            out[i] = (unsigned char)(bits >> (8 * i));
        }
    } else {
        uint32_t bits;
        copy_bytes(&bits, &v, 4);
        for (i = 0; i < 4; i++) {
            out[i] = (unsigned char)(bits >> (8 * i));
        }
    }
}

static tiller_real_t get_real(const unsigned char *in)
{
    tiller_real_t v;
    unsigned int i;
    if (sizeof(tiller_real_t) == 8) {
        uint64_t bits = 0;
        for (i = 0; i < 8; i++) {
            bits |= (uint64_t)in[i] << (8 * i);
        }
        copy_bytes(&v, &bits, 8);
    } else {
        uint32_t bits = 0;
        for (i = 0; i < 4; i++) {
            bits |= (uint32_t)in[i] << (8 * i);
        }
        copy_bytes(&v, &bits, 4);
    }
    return v;
}

static void put_u16(unsigned char *out, unsigned int v)
{
    out[0] = (unsigned char)(v & 0xFF);
    out[1] = (unsigned char)((v >> 8) & 0xFF);
}

static void put_u32(unsigned char *out, unsigned long v)
{
    int i;
    for (i = 0; i < 4; i++) {
        out[i] = (unsigned char)((v >> (8 * i)) & 0xFF);
    }
}

int tl_cobs_encode(const unsigned char *src, int len, unsigned char *dst)
{
    int at = 1, code_at = 0, i;
    unsigned char code = 1;
    for (i = 0; i < len; i++) {
        if (src[i] == 0) {
            dst[code_at] = code;
            code_at = at++;
            code = 1;
        } else {
            dst[at++] = src[i];
            code++;
            if (code == 0xFF) {
                dst[code_at] = code;
                if (i + 1 == len) {
                    /* The data ended with a full block: no empty block after it. */
                    return at;
                }
                code_at = at++;
                code = 1;
            }
        }
    }
    dst[code_at] = code;
    return at;
}

int tl_cobs_decode(unsigned char *buf, int len)
{
    int i = 0, out = 0;
    while (i < len) {
        int code = buf[i++], j;
        if (code == 0 || i + code - 1 > len) {
            return -1;
        }
        for (j = 1; j < code; j++) {
            buf[out++] = buf[i++];
        }
        if (code < 0xFF && i < len) {
            buf[out++] = 0;
        }
    }
    return out;
}

/* A frame of `type` around the n payload bytes already in d->body + 4, sent. */
static void send_frame(tl_device_t *d, int type, int n, tl_write_fn write)
{
    unsigned char *body = d->body;
    int len = 4 + n, at;
    unsigned int crc;
    body[0] = TL_VERSION;
    body[1] = (unsigned char)type;
    put_u16(body + 2, d->seq);
    d->seq = (d->seq + 1) & 0xFFFF;
    crc = tl_crc16(body, len);
    put_u16(body + len, crc);
    at = tl_cobs_encode(body, len + 2, d->tx);
    d->tx[at++] = 0;
    write(d->tx, at);
}

static void send_control(tl_device_t *d, unsigned long k, tl_write_fn write)
{
    int i;
    put_u32(d->body + 4, k);
    for (i = 0; i < TILLER_NU; i++) {
        put_real(d->body + 8 + i * (int)sizeof(tiller_real_t), d->last_u[i]);
    }
    send_frame(d, TL_CONTROL, 4 + TILLER_NU * (int)sizeof(tiller_real_t), write);
}

static void send_error(tl_device_t *d, int code, const char *msg, tl_write_fn write)
{
    int n = 0;
    d->body[4] = (unsigned char)code;
    while (msg[n] != 0 && n < 60) {
        d->body[5 + n] = (unsigned char)msg[n];
        n++;
    }
    send_frame(d, TL_ERROR, 1 + n, write);
}

void tl_init(tl_device_t *d)
{
    d->rx_len = 0;
    d->rx_overflow = 0;
    d->seq = 0;
    d->has_last = 0;
    d->last_k = 0;
    d->steps = 0;
    d->rejected = 0;
    tiller_init(&d->ctrl);
}

/* A whole body (COBS already undone): checked, then answered. */
static void handle(tl_device_t *d, const unsigned char *body, int len, tl_write_fn write)
{
    const unsigned char *p = body + 4;
    int n = len - 6, i;
    if (len < 6 || body[0] != TL_VERSION) {
        d->rejected++;
        return;
    }
    if (tl_crc16(body, len - 2) != ((unsigned int)body[len - 2] | ((unsigned int)body[len - 1] << 8))) {
        d->rejected++;
        return;
    }
    switch (body[1]) {
    case TL_HELLO: {
        double ts = TILLER_TS;
        uint64_t u;
        copy_bytes(&u, &ts, 8);
        tiller_init(&d->ctrl);
        d->has_last = 0;
        d->body[4] = (unsigned char)sizeof(tiller_real_t);
        put_u16(d->body + 5, TILLER_NY);
        put_u16(d->body + 7, TILLER_NR);
        put_u16(d->body + 9, TILLER_NU);
        for (i = 0; i < 8; i++) {
            d->body[11 + i] = (unsigned char)(u >> (8 * i));
        }
        send_frame(d, TL_HELLO, 15, write);
        break;
    }
    case TL_MEASURE: {
        tiller_real_t y[TILLER_NY], r[TILLER_NR > 0 ? TILLER_NR : 1];
        unsigned long k;
        const int sz = (int)sizeof(tiller_real_t);
        if (n != 4 + (TILLER_NY + TILLER_NR) * sz) {
            send_error(d, 1, "MEASURE of the wrong length for this device", write);
            return;
        }
        k = (unsigned long)p[0] | ((unsigned long)p[1] << 8) | ((unsigned long)p[2] << 16) |
            ((unsigned long)p[3] << 24);
        if (!(d->has_last && d->last_k == k)) {
            for (i = 0; i < TILLER_NY; i++) {
                y[i] = get_real(p + 4 + i * sz);
            }
            for (i = 0; i < TILLER_NR; i++) {
                r[i] = get_real(p + 4 + (TILLER_NY + i) * sz);
            }
            tiller_step(&d->ctrl, y, r, d->last_u);
            d->steps++;
            d->last_k = k;
            d->has_last = 1;
        }
        send_control(d, k, write);
        break;
    }
    case TL_RESET:
        tiller_init(&d->ctrl);
        d->has_last = 0;
        break;
    default:
        break;
    }
}

void tl_byte(tl_device_t *d, unsigned char b, tl_write_fn write)
{
    int out;
    if (b != 0) {
        if (d->rx_len < TL_MAX_WIRE) {
            d->rx[d->rx_len++] = b;
        } else {
            d->rx_overflow = 1;
        }
        return;
    }
    if (d->rx_overflow) {
        d->rejected++;
    } else if (d->rx_len > 0) {
        out = tl_cobs_decode(d->rx, d->rx_len);
        if (out < 0 || out > TL_MAX_BODY) {
            d->rejected++;
        } else {
            /* The body is read in rx while the answer is built in d->body. */
            handle(d, d->rx, out, write);
        }
    }
    d->rx_len = 0;
    d->rx_overflow = 0;
}
