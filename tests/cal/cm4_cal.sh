#!/bin/sh
# SPDX-License-Identifier: Zlib
# Servo calibration on the Cortex-M4 demo under qemu-system-arm -M mps2-an386 (make
# test-cal-cortexm). UART0 is qemu's stdio: its input comes from a file of command frames, its
# output (the FBA stream and the replies) goes to a file; calframes splits the replies out.
#  1. an empty page (qemu's memory starts zeroed): R = the defaults; W + S + R = the record
#  2. the stream with the replies taken out equals the host build's stream byte for byte
#     (replies go out between frames only, and the commands change no stream byte)
#  3. the page preloaded with the record (as flash keeps it over a power cycle): R = the record
#  4. the page preloaded with the record, one bit damaged: R = the defaults
set -eu
B=${1:-build}
E=$B/cal
W=$(mktemp -d "$E/cm4.XXXXXX")
F=$E/calframes
ELF=$B/demo/cm4/serial_demo_qemu.elf

fail() {
    echo "test-cal-cortexm: FAIL: $*" >&2
    echo "test-cal-cortexm: the run's files are in $W" >&2
    exit 1
}

# run NAME INPUT [PAGE]: the firmware once (the script, unpaced, then a semihosting exit)
run() {
    extra=
    [ $# -ge 3 ] && extra="-device loader,file=$3,addr=0x3FFC00"
    sh "$(dirname "$0")/../../scripts/sim/qemu_m4.sh" -t 60 "$ELF" \
      -serial stdio $extra < "$2" > "$W/$1.out" 2> "$W/$1.log" || fail "qemu run $1"
    "$F" --split "$W/$1.out" "$W/$1.stream" > "$W/$1.replies"
}

"$F" --record "$W/rec.bin"
REC=$(od -An -v -tx1 "$W/rec.bin" | tr -d ' \n' | tr a-f A-F)
: > "$W/none.bin"
"$F" --commands "$W/none.bin" X
"$F" --commands "$W/cmd1.bin" R "W=$W/rec.bin" S R
"$F" --commands "$W/cmd2.bin" R

# defaults, as the host library computes them
"$F" --commands "$W/def.bin" R
run 1 "$W/cmd1.bin"
[ "$(sed -n 1p "$W/1.replies" | cut -c1-4)" = "r 0 " ] || fail "first reply: $(sed -n 1p "$W/1.replies")"
DEF=$(sed -n 1p "$W/1.replies" | cut -d' ' -f3)
[ "$DEF" != "$REC" ] || fail "the defaults equal the test record"
sed -n 2p "$W/1.replies" | grep -q '^w 0 $' || fail "W: $(sed -n 2p "$W/1.replies")"
sed -n 3p "$W/1.replies" | grep -q '^s 0 $' || fail "S: $(sed -n 3p "$W/1.replies")"
[ "$(sed -n 4p "$W/1.replies")" = "r 0 $REC" ] || fail "R after W+S: $(sed -n 4p "$W/1.replies")"
echo "  empty page: defaults; W + S + R: the record ($(wc -c < "$W/rec.bin") bytes)"

"$B/serial_demo" --fast > "$W/host.fba" 2> /dev/null
cmp -s "$W/host.fba" "$W/1.stream" || fail "the stream without the replies differs from the host's"
echo "  stream without the 4 replies: $(wc -c < "$W/1.stream") bytes, identical to the host build's"

run 2 "$W/cmd2.bin" "$W/rec.bin"
[ "$(sed -n 1p "$W/2.replies")" = "r 0 $REC" ] || fail "boot from the preloaded page: $(sed -n 1p "$W/2.replies")"
echo "  page holding the record at boot: R = the record"

"$F" --damage "$W/rec.bin" "$W/bad.bin"
run 3 "$W/cmd2.bin" "$W/bad.bin"
[ "$(sed -n 1p "$W/3.replies")" = "r 0 $DEF" ] || fail "damaged page: $(sed -n 1p "$W/3.replies")"
echo "  page with one damaged bit: R = the defaults"
rm -rf "$W"
echo "test-cal-cortexm: passed"
