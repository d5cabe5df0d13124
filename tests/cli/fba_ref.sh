#!/bin/sh
# SPDX-License-Identifier: Zlib
# Two decoders written independently must agree on the encoder's bytes (make test-fba-ref):
# pepfap decode (C) and tests/golden/fba_ref.py (Python, from the spec alone, with the reference
# decoder's look-ahead), over every shared .fap file in three configurations.
#   tests/cli/fba_ref.sh TOOL BUILD_DIR       (reference data: $PEPFAP_SHARED, default ref/)
[ $# -eq 2 ] || { echo "usage: fba_ref.sh TOOL BUILD_DIR" >&2; exit 2; }
TOOL=$1 BUILD=$2 SHARED=${PEPFAP_SHARED:-ref}
FBA_REF_DIR=$BUILD/fba-ref
mkdir -p $FBA_REF_DIR; set -e; n=0
for f in $SHARED/data/fap/*/*.fap; do
  for opts in "--profile intra --quant 1" "--profile inter --quant 4 --no-start-codes" \
              "--profile inter --quant 2 --inter-range 3 --intra-period 10"; do
    $TOOL encode "$f" -o $FBA_REF_DIR/s.fba $opts 2>/dev/null
    $TOOL decode $FBA_REF_DIR/s.fba -o $FBA_REF_DIR/s.fap --no-lip-guard 2>/dev/null
    PEPFAP_SHARED=$SHARED python3 tests/golden/fba_ref.py compare $FBA_REF_DIR/s.fba $FBA_REF_DIR/s.fap >$FBA_REF_DIR/log \
      || { echo "test-fba-ref: $f ($opts):"; cat $FBA_REF_DIR/log; exit 1; }
    n=$((n + 1)); done; done
echo "test-fba-ref: $n streams, the C decoder and the spec model agree"
