#!/bin/sh
# SPDX-License-Identifier: Zlib
# Seed corpus for fuzz/fuzz_fba_dec.c: every shared .fap file through `pepfap encode` at a few
# quant levels, profiles and stream forms, each file prefixed by the fuzzer's configuration
# byte (bit 0: integrity expected; bits 2..7: piece size - 1).
#   usage: seeds.sh PEPFAP_TOOL SHARED_DIR OUT_DIR
set -eu
tool=$1 shared=$2 out=$3
mkdir -p "$out"
tmp="$out/.tmp.fba"
n=0
for fap in "$shared"/data/fap/*/*.fap; do
    base=$(basename "$fap" .fap)
    for form in "1 intra --quant=0" "0 inter --quant=1" "0 inter --quant=7" "2 intra --quant=31"; do
        set -- $form
        kind=$1 profile=$2 quant=${3#--quant=}
        case $kind in
            0) extra="" cfg='\004' ;;                 # start codes, pieces of 2
            1) extra="--no-start-codes" cfg='\000' ;;  # plain stream, pieces of 1
            2) extra="--integrity" cfg='\041' ;;       # integrity field, pieces of 9
        esac
        "$tool" encode "$fap" -o "$tmp" --quant "$quant" --profile "$profile" $extra 2>/dev/null
        name="$out/$base-$profile-q$quant-$kind"
        printf "$cfg" > "$name"
        head -c 4000 "$tmp" >> "$name"   # the fuzzer's max_len is 4096
        n=$((n + 1))
    done
done
rm -f "$tmp"
echo "fuzz seeds: $n streams in $out"
