#!/bin/sh
# SPDX-License-Identifier: Zlib
# pepfap render end to end (make render-test): well-formed SVG (xmllint) for one frame, a
# preset, a .fap frame and both contact sheets; usage errors; an .fba stream (pepfap encode) drawn
# exactly as pepfap decode's .fap of it; the HTML animation of a real .fap file played in headless
# Chromium (RENDER_CHROMIUM: its command; empty: not played).
#   tests/cli/render.sh TOOL BUILD_DIR        (reference data: $PEPFAP_SHARED, default ref/)
[ $# -eq 2 ] || { echo "usage: render.sh TOOL BUILD_DIR" >&2; exit 2; }
TOOL=$1 BUILD=$2 SHARED=${PEPFAP_SHARED:-ref}
RENDER_DIR=$BUILD/render
RENDER_FAP=$SHARED/data/fap/crystal-ttvs/7_basic_emotion.fap
RENDER_ANIM=$SHARED/data/fap/crystal-ttvs/interpolation_emot.fap
RENDER_CHROMIUM=${RENDER_CHROMIUM-$(command -v chromium 2>/dev/null)}
set -e; d=$RENDER_DIR; mkdir -p $d; t=$TOOL
$t render --help >/dev/null
for bad in "--frame" "--every 0" "--columns x" "--bogus" "--sheet --html" "--pep 9.9=1" "--pep-sheet --preset joy" \
           "--preset joy $RENDER_FAP" "a.fap b.fap"; do
  st=0; $t render $bad -o $d/bad.svg 2>$d/err.txt || st=$?
  [ "$st" = 2 ] || { echo "render-test: '$bad' exit $st, expected 2"; exit 1; }
  grep -q '^pepfap render: ' $d/err.txt || { echo "render-test: '$bad': no 'pepfap render:' message"; exit 1; }
done
if $t render /nonexistent.fap -o $d/x.svg 2>/dev/null; then echo "render-test: missing file accepted"; exit 1; fi
: > $d/empty.fap; printf '2.1 x 25 1\n\001\377\000junk\n' > $d/garbage.fap
head -c 1500 $RENDER_FAP > $d/cut.fap; $t encode $RENDER_FAP -o - 2>/dev/null | head -c 40 > $d/cut.fba
for bad in empty.fap garbage.fap cut.fap cut.fba; do
  st=0; $t render $d/$bad -o $d/bad.svg 2>$d/err.txt || st=$?
  [ "$st" = 1 ] || { echo "render-test: $bad exit $st, expected 1"; exit 1; }
  grep -q "$bad" $d/err.txt || { echo "render-test: $bad: the message does not name the file"; exit 1; }
done
$t render $d/empty.fap 2>&1 >/dev/null | grep -q ': empty input' ||
  { echo "render-test: an empty file is not reported as empty"; exit 1; }
st=0; $t render --sheet -o /nonexistent/dir/x.svg 2>/dev/null || st=$?
[ "$st" = 1 ] || { echo "render-test: unwritable -o exit $st, expected 1"; exit 1; }
if [ -w /dev/full ]; then st=0; $t render --sheet > /dev/full 2>/dev/null || st=$?
  [ "$st" = 1 ] || { echo "render-test: a full stdout exit $st, expected 1"; exit 1; }; fi
$t render -o $d/neutral.svg
$t render --preset joy --label joy -o - > $d/joy.svg
$t render --pep 3.2=-1 --pep 1.3=1 --no-coupling -o $d/pep.svg
$t render $RENDER_FAP --frame 4 --no-profile -o $d/frame4.svg
$t render --sheet -o $d/presets.svg
$t render --pep-sheet --no-coupling -o $d/peps.svg
[ $(grep -c '<g transform="translate' $d/peps.svg) = 24 ] || { echo "render-test: the PEP sheet is not 24 faces"; exit 1; }
grep -q '>PEP 4.2 = -1</text>' $d/peps.svg || { echo "render-test: no label 'PEP 4.2 = -1'"; exit 1; }
$t render $RENDER_ANIM --sheet --every 16 --columns 5 -o $d/anim-sheet.svg
{ printf '2.1 caf\351 25 7\n'; tail -n +2 $RENDER_FAP; } > $d/latin1.fap
$t render $d/latin1.fap --sheet -o $d/latin1.svg 2>/dev/null; xmllint --noout $d/latin1.svg
xmllint --noout $d/neutral.svg $d/joy.svg $d/pep.svg $d/frame4.svg $d/presets.svg $d/peps.svg $d/anim-sheet.svg
cmp -s $d/neutral.svg $d/joy.svg && { echo "render-test: joy looks neutral"; exit 1; }
[ $(grep -c '<g transform="translate' $d/presets.svg) = 8 ] || { echo "render-test: preset sheet is not 8 faces"; exit 1; }
for e in neutral joy disgust anger sadness fear surprise anxiety; do
  grep -q ">$e</text>" $d/presets.svg || { echo "render-test: no label $e"; exit 1; }; done
[ $(grep -c '<g transform="translate' $d/anim-sheet.svg) = 14 ] || { echo "render-test: 224 frames every 16 is not 14 faces"; exit 1; }
$t encode $RENDER_ANIM -o $d/anim.fba 2>/dev/null
$t render $d/anim.fba --sheet --every 16 --columns 5 -o $d/fba-sheet.svg
xmllint --noout $d/fba-sheet.svg
[ $(grep -c '<g transform="translate' $d/fba-sheet.svg) = 14 ] || { echo "render-test: the .fba sheet is not 14 faces"; exit 1; }
grep -q '(FBA stream)</text>' $d/fba-sheet.svg || { echo "render-test: the .fba was not read as a stream"; exit 1; }
$t decode $d/anim.fba -o $d/anim-dec.fap 2>/dev/null
for k in 0 57 120 223; do
  $t render $d/anim.fba --frame $k -o $d/fba-$k.svg
  $t render $d/anim-dec.fap --hold --frame $k -o $d/dec-$k.svg
  cmp -s $d/fba-$k.svg $d/dec-$k.svg || { echo "render-test: frame $k of the stream differs from pepfap decode's .fap"; exit 1; }
done
$t render $d/anim.fba --html -o $d/fba.html
grep -q 'var FPS=25;' $d/fba.html || { echo "render-test: the stream page does not play at 25 fps"; exit 1; }
$t render $RENDER_ANIM --html -o $d/anim.html
grep -q 'var FPS=25;' $d/anim.html || { echo "render-test: the page does not play at the file's 25 fps"; exit 1; }
if [ -n "$RENDER_CHROMIUM" ]; then
  timeout 120 $RENDER_CHROMIUM --headless --no-sandbox --disable-gpu --virtual-time-budget=2000 \
    --dump-dom file://$(cd "$RENDER_DIR" && pwd)/anim.html 2>/dev/null > $d/anim-dom.html
  grep -q 'id="info">frame [1-9][0-9]* / 223 ' $d/anim-dom.html ||
    { echo "render-test: the animation did not advance in Chromium:"; grep -o 'id="info">[^<]*' $d/anim-dom.html; exit 1; }
  grep -q '<svg xmlns="http://www.w3.org/2000/svg"' $d/anim-dom.html || { echo "render-test: no face in the page"; exit 1; }
  echo "render-test: animation plays in Chromium ($(grep -o 'frame [0-9]* / 223' $d/anim-dom.html) after 2 s virtual time)"
else echo "render-test: chromium not installed, the HTML page was not played"; fi
$t render --sheet --scale 1.5 -o $d/docs-faces.svg
cmp -s $d/docs-faces.svg docs/faces.svg ||
  echo "render-test: warning: docs/faces.svg (the README's contact sheet) is not what the tables draw now: make docs-sheet"
echo "render-test: all render CLI checks passed"
