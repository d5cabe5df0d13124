#!/bin/sh
# SPDX-License-Identifier: Zlib
# pepfap encode / decode / info at the command line (make test-fba-cli): exit codes,
# stdin/stdout, the totals line, concatenated streams.
#   tests/cli/fba.sh TOOL BUILD_DIR           (reference data: $PEPFAP_SHARED, default ref/)
[ $# -eq 2 ] || { echo "usage: fba.sh TOOL BUILD_DIR" >&2; exit 2; }
TOOL=$1 BUILD=$2 SHARED=${PEPFAP_SHARED:-ref}
FBA_REF_DIR=$BUILD/fba-ref
mkdir -p $FBA_REF_DIR; set -e; joy=$SHARED/data/fap/xface/joy.fap
fail() { echo "test-fba-cli: $1"; exit 1; }
$TOOL encode --help >/dev/null || fail "encode --help"
$TOOL info --help >/dev/null || fail "info --help"
st=0; $TOOL encode 2>/dev/null || st=$?; [ $st -eq 2 ] || fail "encode without args: $st"
st=0; $TOOL encode $joy -o - --quant 32 2>/dev/null || st=$?; [ $st -eq 2 ] || fail "--quant 32: $st"
st=0; $TOOL encode $joy -o - --no-start-codes --integrity 2>/dev/null || st=$?; [ $st -eq 2 ] || fail "--integrity without start codes: $st"
st=0; $TOOL encode /nonexistent.fap -o $FBA_REF_DIR/x.fba 2>/dev/null || st=$?; [ $st -eq 1 ] || fail "missing input: $st"
cat $joy | $TOOL encode - -o - --profile intra 2>/dev/null > $FBA_REF_DIR/joy.fba
$TOOL info $FBA_REF_DIR/joy.fba --totals | grep -q "^total: 108 frames (108 intra, 0 inter)" || fail "info totals"
[ $($TOOL info $FBA_REF_DIR/joy.fba | wc -l) -eq 110 ] || fail "info: one line per frame"
$TOOL encode $joy -o - --integrity 2>/dev/null | $TOOL info - --integrity --totals | grep -q "^total: 108 frames" || fail "integrity stream"
st=0; $TOOL info $FBA_REF_DIR/joy.fba --integrity >/dev/null 2>&1 || st=$?; [ $st -eq 1 ] || fail "CRC errors must exit 1: $st"
cat $FBA_REF_DIR/joy.fba $FBA_REF_DIR/joy.fba | $TOOL info - --totals | grep -q "^total: 216 frames (216 intra, 0 inter)" || fail "info: concatenated streams"
st=0; $TOOL info /dev/null >/dev/null 2>&1 || st=$?; [ $st -eq 1 ] || fail "info of an empty file must exit 1: $st"
st=0; $TOOL info $FBA_REF_DIR/nonexistent.fba >/dev/null 2>&1 || st=$?; [ $st -eq 1 ] || fail "info of a missing file: $st"
st=0; $TOOL decode /dev/null -o $FBA_REF_DIR/x.fap 2>/dev/null || st=$?; [ $st -eq 1 ] || fail "decode of an empty file must exit 1: $st"
st=0; $TOOL decode $FBA_REF_DIR/joy.fba -o /nonexistent/x.fap 2>/dev/null || st=$?; [ $st -eq 1 ] || fail "decode to an unwritable file: $st"
st=0; $TOOL decode 2>/dev/null || st=$?; [ $st -eq 2 ] || fail "decode without args: $st"
if [ -c /dev/full ]; then st=0; $TOOL encode $joy -o /dev/full 2>/dev/null || st=$?
  [ $st -eq 1 ] || fail "encode to a full device must exit 1: $st"; [ -c /dev/full ] || fail "encode removed /dev/full"; fi
$TOOL decode $FBA_REF_DIR/joy.fba 2>/dev/null | head -1 | grep -q "^2.1 joy.fba 25 108$" || fail "decode to stdout"
echo "test-fba-cli: encode and info behave"
