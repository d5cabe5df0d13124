#!/bin/sh
# SPDX-License-Identifier: Zlib
# pepfap speak (issue 15 item 2): "papa mama" against espeak-ng's own phoneme times, the .wav
# against espeak-ng -w, the three output kinds, usage and a missing espeak-ng.
# usage: run.sh BUILD_DIR
set -u
B=$1
P=$(cd "$B" && pwd)/pepfap
T=$B/speak
mkdir -p "$T"
fail=0
check() { if [ "$1" -ne 0 ]; then echo "FAIL: $2"; fail=1; else echo "  ok: $2"; fi; }

if ! command -v espeak-ng > /dev/null 2>&1; then
    echo "== test-speak: espeak-ng is not installed (Debian package espeak-ng): FAILED"
    exit 1
fi
echo "== pepfap speak"
"$B/speak/es_phonemes" "papa mama" > "$T/pm.phon" && espeak-ng -w "$T/cli.wav" "papa mama"
check $? "espeak-ng's own phoneme times and audio"
for fps in 25 10 50; do
    "$P" speak "papa mama" --fps $fps -o "$T/pm$fps.pep" --wav "$T/pm$fps.wav" &&
        python3 tests/speak/check.py "$T/pm$fps.pep" "$T/pm.phon" "$T/pm$fps.wav" "$T/cli.wav"
    check $? "papa mama at $fps fps: lips closed on p/m, jaw open on the vowels, within a frame; closed at the end; wav = espeak-ng -w, same length"
done

# the other kinds: the same frames (a .fap of the track's FAPs; the .fba decodes to as many frames)
"$P" speak "papa mama" --expression sadness -o "$T/pm.fap" && "$P" speak "papa mama" --expression sadness -o "$T/pm.fba" &&
    "$P" speak "papa mama" --expression sadness -o "$T/pms.pep" && "$P" encode "$T/pms.pep" --profile intra -o "$T/pms.fba" 2> /dev/null
check $? ".fap, .fba and .pep written"
n_fap=$(sed -n 1p "$T/pm.fap" | awk '{print $4}')
n_pep=$(grep -c '^frame ' "$T/pms.pep")
[ "$n_fap" = "$n_pep" ]
check $? ".fap frame count $n_fap = track frames $n_pep"
"$P" decode "$T/pm.fba" -o "$T/pm_dec.fap" 2> "$T/dec.err" && "$P" decode "$T/pms.fba" -o "$T/pms_dec.fap" 2> /dev/null &&
    [ "$(sed -n 1p "$T/pm_dec.fap" | awk '{print $4}')" = "$n_pep" ] && grep -q ' 0 dropped' "$T/dec.err" &&
    [ "$(sed -n 1p "$T/pms_dec.fap" | awk '{print $4}')" = "$n_pep" ]
check $? ".fba decodes to the track's $n_pep frames, none dropped (as pepfap encode of the .pep does)"
# the upper face keeps sadness: brow 1.2 (both sides) the same in every frame and not neutral
awk '/^frame / { if (!n++) { a = $4; b = $5 } else if ($4 != a || $5 != b) bad = 1 } END { exit !(n > 0 && !bad && a != 0) }' "$T/pms.pep"
check $? "--expression sadness holds the brows while speaking"

# usage and failures
"$P" speak --help | grep -q '^usage: pepfap speak'
check $? "--help: usage on stdout, exit 0"
"$P" speak "papa" > /dev/null 2> "$T/err"; rc=$?
[ $rc -eq 2 ] && grep -q '^pepfap speak: no output' "$T/err"
check $? "no -o: exit 2 ($rc)"
"$P" speak "papa" -o "$T/x.txt" 2> "$T/err"; rc=$?
[ $rc -eq 2 ]
check $? "unknown output kind: exit 2 ($rc)"
"$P" speak "papa" -o "$T/x.pep" --expression nosuch 2> "$T/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'unknown expression' "$T/err"
check $? "unknown expression: exit 2 ($rc)"
"$P" speak "papa" -o "$T/x.pep" --voice nosuch-voice 2> "$T/err"; rc=$?
[ $rc -eq 1 ] && grep -q "^pepfap speak: espeak-ng has no voice" "$T/err" && [ ! -e "$T/x.pep" ]
check $? "unknown voice: exit 1 ($rc), nothing written"
rm -f "$T/x.pep"
PATH=/nonexistent "$P" speak "papa" -o "$T/x.pep" 2> "$T/err"; rc=$?
[ $rc -eq 1 ] && grep -q "^pepfap speak: espeak-ng is not installed" "$T/err" && [ ! -e "$T/x.pep" ]
check $? "no espeak-ng on PATH: exit 1 ($rc): $(cat "$T/err")"
PEPFAP_ESPEAK_LIB=/nonexistent/libespeak-ng.so.1 "$P" speak "papa" -o "$T/x.pep" 2> "$T/err"; rc=$?
[ $rc -eq 1 ] && grep -q "espeak-ng is not installed" "$T/err"
check $? "no espeak-ng library: exit 1 ($rc)"
# the demo script's say: the host sender expands it into visemes lines the board plays
D=$(cd "$B" && pwd)/serial_demo
printf 'idle on\nexpr joy 0.5 in 0.2\nsay "Hello, I am a face that talks, and this sentence is long enough to need more than one line of visemes."  # two lines\nhold 0.2\n' > "$T/say.script"
"$D" --script "$T/say.script" --expand > "$T/say.expanded"
check $? "serial_demo --expand"
nv=$(grep -c '^visemes ' "$T/say.expanded")
long=$(awk 'length($0) > 160' "$T/say.expanded" | wc -l)
[ "$nv" -ge 2 ] && [ "$long" -eq 0 ] && ! grep -q '^say' "$T/say.expanded"
check $? "a long say becomes $nv visemes lines of <= 160 characters"
# the expanded script plays as it is (as the board would get it) and gives the same stream
"$D" --script "$T/say.script" --fast --dump "$T/say1.fap" > "$T/say1.fba" 2> /dev/null &&
    "$D" --script "$T/say.expanded" --fast > "$T/say2.fba" 2> /dev/null && cmp -s "$T/say1.fba" "$T/say2.fba"
check $? "the sender plays the expanded script: the same bytes as the board's script"
# the length: 0.2 s + the visemes lines' last keys + 0.2 s
want=$(awk '/^visemes / { n = split($NF, a, ":"); ms += a[2] } END { printf "%d", (200 + ms + 200) * 25 / 1000 + 0.5 }' "$T/say.expanded")
got=$(sed -n 1p "$T/say1.fap" | awk '{print $4}')
[ "$got" = "$want" ]
check $? "say played over its track: $got frames (want $want)"
printf 'say hello\n' > "$T/bad.script"
"$D" --script "$T/bad.script" --expand > /dev/null 2> "$T/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'bad.script:1: say needs a text in double quotes' "$T/err"
check $? "say without quotes: exit 1 ($rc) with the line"
printf 'say "hello"\n' > "$T/say0.script"
PATH=/nonexistent "$D" --script "$T/say0.script" --expand > /dev/null 2> "$T/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'espeak-ng is not installed' "$T/err"
check $? "say without espeak-ng: exit 1 ($rc)"

# make demo's built-in script (no espeak-ng needed: its track is compiled in)
"$D" --fast --dump "$T/demo.fap" > /dev/null 2>&1 && python3 tests/speak/demo_check.py "$T/demo.fap"
check $? "the built-in demo blinks, glances and says its line, the mouth at rest at the end"
printf 'idle off\nneutral in 0 hold 0.4\n' > "$T/quiet.script"
"$D" --script "$T/quiet.script" --fast --dump "$T/quiet.fap" > /dev/null 2>&1 &&
    [ "$(awk 'NR > 1 && NR % 2 == 1 { for (i = 2; i <= NF; i++) if ($i != 0) bad = 1 } END { print bad + 0 }' "$T/quiet.fap")" = 0 ]
check $? "idle off: a neutral face stays exactly neutral (no blink, glance or breath)"

[ $fail -eq 0 ] && echo "test-speak: all passed" || echo "test-speak: FAILED"
exit $fail
