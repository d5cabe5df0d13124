#!/bin/sh
# SPDX-License-Identifier: Zlib
# Runs one Cortex-M bench ELF under qemu-system-arm and prints RESULT/CHECK/STACK/... lines
# tagged with the target (see bench/arm/target.c for the two counting methods).
#   run_arm.sh TARGET MACHINE ELF [icount|trace]
name=$1 machine=$2 elf=$3 mode=${4:-icount} dir=$(dirname "$0")
command -v qemu-system-arm >/dev/null || { echo "FAIL target=$name qemu-system-arm not installed"; exit 0; }
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
qemu="qemu-system-arm -M $machine -nographic -monitor none -serial none -semihosting -kernel $elf"
if [ "$mode" = trace ]; then
    mkfifo "$tmp/log"
    awk -f "$dir/arm/count.awk" < "$tmp/log" > "$tmp/counts" &
    awk_pid=$!
    timeout 3000 $qemu -d in_asm,exec,nochain -D "$tmp/log" > "$tmp/out" 2>&1
    rc=$?
    wait $awk_pid
else
    # The ELF was built for this shift (BENCH_ICOUNT_SHIFT, mk/bench.mk).
    timeout 600 $qemu -icount shift=8,sleep=off > "$tmp/out" 2>&1
    rc=$?
    sed -n 's/^ICOUNT /RESULT /p' "$tmp/out" > "$tmp/counts"
fi
grep -q 'BENCH end' "$tmp/out" || { echo "FAIL target=$name qemu exit $rc"; tail -5 "$tmp/out" >&2; exit 0; }
sed -n "s/^\(CHECK\|STACK\|NOTE\|ENCBITS\) /\1 target=$name /p" "$tmp/out"
sed "s/^\(RESULT\|WARN\) /\1 target=$name /" "$tmp/counts"
