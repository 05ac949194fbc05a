# The tiller device firmware for QEMU's mps2-an386 (Cortex-M4F):
#   make -C firmware/mps2-an386 EXPERIMENT=examples/usv_xg0_dlqt.toml
# exports the experiment's controller in f32 (tiller export --type f32) and builds
# build/firmware.elf; run it with
#   qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
#       -serial pty -kernel firmware/mps2-an386/build/firmware.elf
# and `tiller hil EXPERIMENT --port <the pty QEMU names>`.
#
# -ffp-contract=off keeps every product and sum rounded separately, as the tiller-core
# runtime computes them (the M4F has a fused multiply-add), so the firmware's controls
# equal `tiller simulate --type f32` bit for bit.

EXPERIMENT ?= $(error give EXPERIMENT=path/to/experiment.toml)
TILLER ?= tiller
CC = arm-none-eabi-gcc
HERE := $(dir $(abspath $(lastword $(MAKEFILE_LIST))))
ROOT := $(abspath $(HERE)/../..)
BUILD ?= $(HERE)build
# EXPERIMENT as the caller wrote it: absolute, or relative to where make was invoked
# (the shell's PWD, which make -C does not change), or to the repository root.
EXP = $(firstword $(wildcard $(EXPERIMENT) $(PWD)/$(EXPERIMENT) $(ROOT)/$(EXPERIMENT)))
CFLAGS = -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
	-std=c99 -O2 -ffp-contract=off -ffreestanding -fno-builtin \
	-Wall -Wextra -Werror -pedantic -I$(BUILD)/gen -I$(HERE)../common -I$(HERE)
LDFLAGS = -nostdlib -T $(HERE)linker.ld -Wl,--gc-sections
SRC = $(HERE)startup.c $(HERE)uart.c $(HERE)main.c $(HERE)../common/tiller_link.c \
	$(BUILD)/gen/tiller_controller.c

.PHONY: all clean FORCE
all: $(BUILD)/firmware.elf

# The controller is exported anew at every build: the experiment file is the source.
$(BUILD)/gen/tiller_controller.c: FORCE
	mkdir -p $(BUILD)/gen
	test -n "$(EXP)" || { echo "EXPERIMENT=$(EXPERIMENT): no such file"; exit 2; }
	$(TILLER) export $(abspath $(EXP)) --lang c --type f32 --out $(BUILD)/gen

$(BUILD)/firmware.elf: $(BUILD)/gen/tiller_controller.c $(SRC) $(HERE)linker.ld
	$(CC) $(CFLAGS) $(SRC) $(LDFLAGS) -lgcc -o $@

clean:
	rm -rf $(BUILD)
