#!/bin/sh
# SPDX-License-Identifier: Zlib
# pepfap fap as a user sees it (make check-cli-fap): exit codes, the .fap shape, one value
# checked by hand (joy: PEP 3.2 = 0.74 -> Q14 12124; F12 = 12124 * 480 / 16384 = 355.2 -> 355).
#   tests/cli/fap.sh TOOL BUILD_DIR
[ $# -eq 2 ] || { echo "usage: fap.sh TOOL BUILD_DIR" >&2; exit 2; }
TOOL=$1 BUILD=$2
set -e; t=$TOOL
$t fap --help >/dev/null
for bad in "--preset nosuch" "--pep 1.1=1.5" "--pep 4.1L=0" "--blend joy" "--frobnicate"; do
  rc=0; $t fap $bad >/dev/null 2>&1 || rc=$?
  [ $rc -eq 2 ] || { echo "check-cli-fap: '$bad' exited $rc, want 2"; exit 1; }; done
$t fap --preset joy > $BUILD/joy.fap
[ "$(head -1 $BUILD/joy.fap)" = "2.1 pepfap 25 1" ] || { echo "check-cli-fap: bad header"; exit 1; }
[ "$(wc -l < $BUILD/joy.fap)" -eq 3 ] || { echo "check-cli-fap: want 3 lines"; exit 1; }
$t fap --preset joy --table | grep -q '^F12  raise_l_cornerlip  *355  MNS' || { echo "check-cli-fap: joy F12 != 355"; exit 1; }
rc=0; $t fap --preset joy -o /nonexistent/dir/x.fap 2>$BUILD/fap-err.txt || rc=$?; [ $rc -eq 1 ] || { echo "check-cli-fap: unwritable -o exited $rc"; exit 1; }
if [ -w /dev/full ]; then rc=0; $t fap --preset joy > /dev/full 2>/dev/null || rc=$?
  [ $rc -eq 1 ] || { echo "check-cli-fap: a full stdout exited $rc, want 1"; exit 1; }; fi
grep -q '^pepfap fap: /nonexistent/dir/x.fap: cannot write: ' $BUILD/fap-err.txt || { echo "check-cli-fap: unwritable -o: message does not name the file"; exit 1; }
for bad in "--pep 1.1=nan" "--pep 1.1=inf" "--pep 1.1=0.5junk" "--pep 1.1=1e309" "--pep 1.1=0x0.8" "--pep 9.9=1" "--preset joy@2" "--preset joy@" "--blend joy:anger:2" "--pep"; do
  rc=0; $t fap $bad >/dev/null 2>$BUILD/fap-err.txt || rc=$?
  [ $rc -eq 2 ] || { echo "check-cli-fap: '$bad' exited $rc, want 2"; exit 1; }
  [ $(wc -l < $BUILD/fap-err.txt) -eq 1 ] && grep -q '^pepfap fap: --' $BUILD/fap-err.txt ||
    { echo "check-cli-fap: '$bad': want one line 'pepfap fap: --...'"; cat $BUILD/fap-err.txt; exit 1; }; done
grep -qx 'pepfap fap: --pep needs a value' $BUILD/fap-err.txt || { echo "check-cli-fap: bad message for a missing --pep value"; exit 1; }
echo "check-cli-fap: ok"
