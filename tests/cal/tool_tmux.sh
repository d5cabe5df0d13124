#!/bin/sh
# SPDX-License-Identifier: Zlib
# `pepfap servo --calibrate` driven through tmux (send-keys / capture-pane) against calboard, a
# simulated board (the library's command handler on a pty, an FBA stream on the same line):
#  1. the tool reads the board's record (the defaults: no stored record yet)
#  2. the jaw (hard limits 1000..1800) is moved with keys and neutral 1050 / min 1020 / max 1700
#     are marked; moving past 1800 is refused by the board and shown as refused
#  3. brow_l is reversed, w writes and stores: the "EEPROM" file holds exactly those values
#  4. the board's log shows the jaw moved to 1800 and never past it
#  5. a restarted board boots from the stored record, and the tool shows it
# Every wait is bounded; the tmux session and the board are stopped on exit.
set -eu
B=${1:-build}
mkdir -p "$B/cal"
W=$(mktemp -d "$B/cal/work.XXXXXX")
S=pepfap_cal_$$
BOARD=

cleanup() {
    tmux kill-session -t "$S" 2>/dev/null || true
    [ -n "$BOARD" ] && kill "$BOARD" 2>/dev/null || true
    BOARD=
}
trap cleanup EXIT
trap 'cleanup; exit 130' INT TERM

fail() {
    echo "test-cal-tool: FAIL: $*" >&2
    tmux capture-pane -p -t "$S" 2>/dev/null | sed 's/^/  screen: /' >&2 || true
    cleanup
    echo "test-cal-tool: the run's files are in $W" >&2
    exit 1
}

start_board() {
    : > "$W/board.out"
    "$B/cal/calboard" "$W/tty" --eeprom "$W/eeprom.bin" --log "$W/pos.log" --seconds 100 > "$W/board.out" 2> "$W/board.err" &
    BOARD=$!
    i=0
    while ! grep -q '^boot:' "$W/board.out"; do
        i=$((i + 1)); [ $i -gt 100 ] && fail "calboard did not start"; sleep 0.05
    done
}
stop_board() { kill "$BOARD"; wait "$BOARD" || true; BOARD=; }

# wait_screen TEXT: until the tool's screen shows TEXT (at most 15 s)
wait_screen() {
    i=0
    while ! tmux capture-pane -p -t "$S" | grep -q -- "$1"; do
        i=$((i + 1)); [ $i -gt 300 ] && fail "the screen never showed '$1'"; sleep 0.05
    done
}
# wait_jaw US: until the board's log shows the jaw (channel 0) at US (at most 15 s). The tool's
# screen shows the position it commanded, answered at once; the board slews there at 40 us a
# frame, so the servo arrives later (0.8 s for 1020 -> 1800, longer on a loaded machine). A step
# that must see the servo there waits for the board, not for a fixed time.
wait_jaw() {
    i=0
    while ! awk -v us="$1" '$2 == us { found = 1 } END { exit !found }' "$W/pos.log" 2>/dev/null; do
        i=$((i + 1)); [ $i -gt 300 ] && fail "the board's jaw never reached $1 us (log: $(tail -1 "$W/pos.log" 2>/dev/null))"; sleep 0.05
    done
}
# keys KEY COUNT: presses KEY COUNT times (the tool reads its terminal byte by byte and answers
# them in order: none is lost; the caller waits for the screen of the last one)
keys() {
    n=0
    while [ $n -lt "$2" ]; do
        tmux send-keys -t "$S" "$1"
        n=$((n + 1))
    done
}
start_tool() {
    tmux new-session -d -s "$S" -x 110 -y 30 "$B/pepfap servo --calibrate $W/tty; echo TOOL-EXIT \$?; sleep 30"
}

start_board
grep -q 'boot: defaults' "$W/board.out" || fail "a board without a record must boot on the defaults"
start_tool
wait_screen 'record read from'
wait_screen '> *0 jaw .*1000 .*1000 .*1000 .*1800'

# jaw: 1000 -> 1050, mark neutral; back to 1020 (1 us steps at the end), mark min; -> 1700, max
keys l 5; wait_screen 'jaw at 1050 us'
keys n 1; wait_screen 'jaw neutral = 1050'
keys h 2; keys , 10; wait_screen 'jaw at 1020 us'
keys '[' 1; wait_screen 'jaw min = 1020'
keys l 68; wait_screen 'jaw at 1700 us'
keys ']' 1; wait_screen 'jaw max = 1700'
# on to the hard limit 1800, then one step more: refused
keys l 10; wait_screen 'jaw at 1800 us'; wait_jaw 1800
keys . 1; wait_screen 'refused: 1801 us is outside jaw'
# brow_l reversed, then write + store
keys j 1; wait_screen '> *1 brow_l'
keys r 1; wait_screen 'brow_l direction -1'
keys w 1; wait_screen 'stored: done'
tmux capture-pane -p -t "$S" | sed 's/^/  /' | sed -n '4,14p'
keys q 1; wait_screen 'TOOL-EXIT 0'
tmux kill-session -t "$S"

# the stored record
"$B/cal/calboard" --print "$W/eeprom.bin" > "$W/record.txt"
grep -q '^ch 0 neutral 1050 min 1020 max 1700 trim 0 dir 1$' "$W/record.txt" || fail "jaw record: $(head -1 "$W/record.txt")"
grep -q '^ch 1 neutral 1500 min 1100 max 1900 trim 0 dir -1$' "$W/record.txt" || fail "brow_l record: $(sed -n 2p "$W/record.txt")"
grep -q '^ch 2 neutral 1500 min 1100 max 1900 trim 0 dir -1$' "$W/record.txt" || fail "brow_r must keep its defaults"
# the jaw's positions: reached 1800, never beyond, steps of at most its slew (40 us)
awk 'BEGIN { prev = 1000; max = 0 } { if ($2 > max) max = $2; d = $2 - prev; if (d < 0) d = -d;
     if (d > 40) { print "step " d " at tick " $1; exit 1 } prev = $2 }
     END { if (max != 1800) { print "jaw max " max; exit 1 } }' "$W/pos.log" || fail "jaw positions"
echo "  record stored: $(head -1 "$W/record.txt"); jaw reached 1800 us, never past it, steps <= 40 us"

# a restarted board boots from the stored record; the tool shows it
stop_board
start_board
grep -q 'boot: stored record' "$W/board.out" || fail "the restarted board did not boot from the stored record"
start_tool
wait_screen '> *0 jaw .*1050 .*1020 .*1050 .*1700'
keys q 1; wait_screen 'TOOL-EXIT 0'
echo "  restarted board: boots from the stored record, the tool reads it back"
cleanup
rm -rf "$W"
echo "test-cal-tool: passed"
