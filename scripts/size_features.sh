#!/usr/bin/env bash
# SPDX-License-Identifier: Zlib
# Flash and static RAM per pepfap.mk feature and target, from the -Os objects that `make size`
# builds (build/cross/TARGET/obj): the sum over the feature's objects, before the linker's
# --gc-sections drops unused functions (so an upper bound). Prints a Markdown table.
# Flash = text + data (+ rodata, inside text for these toolchains); RAM = data + bss.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
list() { make -s --no-print-directory -f - <<MK
PEPFAP_DIR := .
include pepfap.mk
all: ; @echo \$(notdir \$($1))
MK
}
core=$(list PEPFAP_CORE_SRCS); fba=$(list PEPFAP_FBA_SRCS); enc=$(list PEPFAP_ENC_SRCS)
dec=$(list PEPFAP_DEC_SRCS); servo=$(list PEPFAP_SERVO_SRCS)
sum() { # target size-tool files...
    local t=$1 tool=$2; shift 2
    local objs=(); for f in "$@"; do objs+=("$BUILD/cross/$t/obj/${f%.c}.o"); done
    "$tool" "${objs[@]}" | awk 'NR > 1 { fl += $1 + $2; ram += $2 + $3 } END { printf "%d B / %d B", fl, ram }'
}
echo "| feature (pepfap.mk list) | files | ATmega328P flash / RAM | Cortex-M0+ flash / RAM |"
echo "|---|---|---|---|"
row() { local name=$1; shift; echo "| $name | $(echo "$@" | wc -w) | $(sum avr avr-size "$@") | $(sum m0plus arm-none-eabi-size "$@") |"; }
row "core: pep_to_fap, expressions, FAP table (\`PEPFAP_CORE_SRCS\`)" $core
row "+ encoder (\`PEPFAP_FBA_SRCS PEPFAP_ENC_SRCS\`)" $fba $enc
row "+ decoder (\`PEPFAP_FBA_SRCS PEPFAP_DEC_SRCS\`)" $fba $dec
row "+ servos (\`PEPFAP_SERVO_SRCS\`)" $servo
