// A tiller device on an Arduino or ESP32 board: the controller exported by
// `tiller export EXPERIMENT --lang c --type f32 --out firmware/arduino/tiller_device`
// behind the serial protocol (docs/protocol.md), on the board's USB serial port.
//
// Before building, put next to this file: tiller_controller.h and tiller_controller.c
// (the export above) and tiller_link.h and tiller_link.c (from firmware/common). Build
// with floating-point contraction off so the controls equal `tiller simulate --type f32`
// bit for bit: in the Arduino IDE add `compiler.c.extra_flags=-ffp-contract=off` (and
// the same for compiler.cpp.extra_flags) to platform.local.txt; in PlatformIO,
// `build_flags = -ffp-contract=off`. The ESP32's FPU fuses multiply-adds otherwise.

#include "tiller_link.h"

static tl_device_t dev;

static void send_bytes(const unsigned char *bytes, int n)
{
    Serial.write(bytes, n);
}

void setup()
{
    Serial.begin(115200);
    tl_init(&dev);
}

void loop()
{
    while (Serial.available() > 0) {
        tl_byte(&dev, (unsigned char)Serial.read(), send_bytes);
    }
}
