#!/bin/sh
# SPDX-License-Identifier: Zlib
# Every shared .fap file encoded by `pepfap encode` in each configuration, decoded by the spec
# model (tests/golden/fba_ref.py) and checked against the file's own values (make
# test-roundtrip-files). File i, configuration j: fap_quant (6 i + j) mod 32, so the 10 files x 6
# cover 0..31 (files in byte order, as make's $(sort) had them).
#   tests/cli/roundtrip_files.sh TOOL BUILD_DIR CLAMP MEANING CONFIG...
#   CLAMP: syntax | default | main; MEANING: auto | --lr | --flagged | "" (mk/roundtrip.mk explains)
[ $# -ge 5 ] || { echo "usage: roundtrip_files.sh TOOL BUILD_DIR CLAMP MEANING CONFIG..." >&2; exit 2; }
TOOL=$1 BUILD=$2 RT_CLAMP=$3 RT_MEANING=$4 SHARED=${PEPFAP_SHARED:-ref}; shift 4
RT_DIR=$BUILD/roundtrip
LC_ALL=C; export LC_ALL
mkdir -p $RT_DIR; set -e; i=0; n=0; meaning="$RT_MEANING"
if [ "$meaning" = auto ]; then meaning=""
  if $TOOL encode --help 2>&1 | grep -q -- '--no-lr'; then meaning=--lr; fi; fi
for f in $SHARED/data/fap/*/*.fap; do j=0
  for opts in "$@"; do
    q=$(( (6 * i + j) % 32 )); integ=""; case "$opts" in *--integrity*) integ=--integrity;; esac
    $TOOL encode "$f" -o $RT_DIR/file.fba --quant $q $opts 2>/dev/null \
      || { echo "test-roundtrip: pepfap encode $f --quant $q $opts failed"; exit 1; }
    PEPFAP_SHARED=$SHARED python3 tests/golden/fba_ref.py check-file "$f" $RT_DIR/file.fba $q $RT_CLAMP $integ $meaning >$RT_DIR/file.log \
      || { echo "test-roundtrip: $f --quant $q $opts:"; cat $RT_DIR/file.log; exit 1; }
    n=$((n + 1)); j=$((j + 1)); done; i=$((i + 1)); done
echo "test-roundtrip: $n encodes of $i shared files (fap_quant (6 file + config) mod 32, clamp rule '$RT_CLAMP', meaning '$(case "$meaning" in *--flagged*) echo flagged FAPs coded;; *) echo Xface: unflagged = 0;; esac)$(case "$meaning" in *--lr*) echo " + left/right fill";; esac)'): the spec model decodes every frame as the quantiser rule says"
