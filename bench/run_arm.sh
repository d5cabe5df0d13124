#!/bin/sh
# Runs one Cortex-M bench ELF under qemu-system-arm, counts instructions with bench/arm/count.awk
# and prints RESULT/CHECK/STACK lines tagged with the target.
name=$1 machine=$2 elf=$3 dir=$(dirname "$0")
command -v qemu-system-arm >/dev/null || { echo "FAIL target=$name qemu-system-arm not installed"; exit 0; }
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
mkfifo "$tmp/log"
awk -f "$dir/arm/count.awk" < "$tmp/log" > "$tmp/counts" &
awk_pid=$!
timeout 600 qemu-system-arm -M "$machine" -nographic -monitor none -serial none -semihosting \
    -kernel "$elf" -d in_asm,exec,nochain -D "$tmp/log" > "$tmp/out" 2>&1
rc=$?
wait $awk_pid
grep -q 'BENCH end' "$tmp/out" || { echo "FAIL target=$name qemu exit $rc"; tail -5 "$tmp/out" >&2; exit 0; }
sed -n "s/^\(CHECK\|STACK\) /\1 target=$name /p" "$tmp/out"
sed "s/^\(RESULT\|WARN\) /\1 target=$name /" "$tmp/counts"
