#!/bin/sh
# SPDX-License-Identifier: Zlib
# The receiver against the host tool (mk/receiver.mk, make test-receiver):
#   run.sh avr|cm4 FIRMWARE.elf TOOL HARNESS OUTDIR STREAM.fba...
# For every stream, the PCA9685 writes of the firmware (avr: captured on the TWI bus by the
# simavr harness; cm4: printed on UART0 under qemu) must equal `pepfap servo --pca9685 --relax`
# on the same bytes, line for line: the power-up writes, one write per frame period (decoded
# frame, dropped frame, or missing frame after the sender stopped), and the last one with every
# output off. HARNESS is tests/receiver/simavr_rx for avr, unused for cm4.
set -u
kind=$1 elf=$2 tool=$3 harness=$4 out=$5
shift 5
mkdir -p "$out"
fail=0
for s in "$@"; do
    name=$(basename "$s" .fba)
    host="$out/$name.host" fw="$out/$name.$kind" log="$out/$name.$kind.log"
    "$tool" servo --pca9685 --relax "$s" | sed 's/ *#.*//' | grep -E '^(init|frame) ' > "$host"
    case $kind in
    avr) timeout 600 "$harness" "$elf" "$s" 40 120 > "$fw.raw" 2> "$log"; rc=$? ;;
    cm4) sh scripts/sim/qemu_m4.sh -t 300 "$elf" -serial stdio < "$s" > "$fw.raw" 2> "$log"; rc=$?
         grep '^# FRAMES' "$fw.raw" >> "$log" ;;
    esac
    grep -E '^(init|frame) ' "$fw.raw" > "$fw"
    n=$(grep -c '^frame ' "$host")
    last=$(tail -n 1 "$host" | awk '{ for (i = 4; i <= NF; i += 4) if ($(i + 3) != "10") { print "on"; exit } print "off" }')
    if [ "$rc" -ne 0 ]; then
        echo "  $name: FAILED, the firmware did not stop by itself (status $rc); see $log"; fail=1
    elif [ "$n" -lt 2 ] || [ "$last" != off ]; then
        echo "  $name: FAILED, the host output is not a stream that relaxes to off ($host)"; fail=1
    elif cmp -s "$host" "$fw"; then
        echo "  $name: $n PCA9685 frame writes + 5 power-up writes, identical to pepfap servo ($(grep -h -o -E 'FRAMES [0-9]+ DROPS [0-9]+ IDLES [0-9]+' "$log" "$fw.raw" 2>/dev/null | head -n 1))"
    else
        echo "  $name: FAILED, the writes differ from pepfap servo --pca9685 --relax:"
        diff "$host" "$fw" | head -n 6; fail=1
    fi
done
exit $fail
