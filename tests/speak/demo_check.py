# SPDX-License-Identifier: Zlib
"""make demo's face lives (issue 15): the built-in script's frames, as the sender dumps them
(serial_demo --fast --dump), blink, glance and say the line.

usage: demo_check.py DUMP.fap
Expectations from the script (examples/serial_demo/script.c) and the cited idle figures, not from
the code's output: 13.4 s = 335 frames; blinks every 1 to 7 s (include/pepfap_anim.h), so at
least 2 beyond the script's own 2 'blink' steps; saccades every 0.8 to 3 s, so at least 4 jumps
of the eyeballs; the visemes line starts at 10.24 s (frame 256) and lasts 1.64 s (41 frames),
its bilabial m at 720 ms (frame 274) between the open vowels a at 560 and 760 ms.
"""
import sys

lines = open(sys.argv[1]).read().split("\n")
hdr = lines[0].split()
rows = []
i = 1
while i + 1 < len(lines) and lines[i].strip():
    mask, vals = lines[i].split(), lines[i + 1].split()
    d, k = {}, 1
    for n, f in enumerate(mask):
        if f == "1":
            d[n + 1] = int(vals[k])
            k += 1
    rows.append(d)
    i += 2
fails = []
if len(rows) != 335 or hdr[3] != "335":
    fails.append("%d frames, want 335" % len(rows))
lid = [r.get(19, 0) for r in rows]  # close_t_l_eyelid
top = max(lid)
closed = [v > top * 0.6 for v in lid]
blinks = sum(1 for k in range(1, len(closed)) if closed[k] and not closed[k - 1])
if blinks < 4:
    fails.append("%d blinks in 13.4 s (2 scripted + at least 2 idle)" % blinks)
yaw = [r.get(23, 0) for r in rows]  # yaw_l_eyeball
jumps = sum(1 for k in range(1, len(yaw)) if abs(yaw[k] - yaw[k - 1]) > 2000)
if jumps < 4:
    fails.append("%d eyeball jumps (saccades)" % jumps)
jaw = [r.get(3, 0) for r in rows]  # open_jaw
speech = jaw[256:297]
if max(speech) < 300:
    fails.append("the jaw does not open while the line is said: max %d" % max(speech))
if not (jaw[274] * 3 <= max(jaw[270:274]) and jaw[274] * 3 <= max(jaw[275:279])):
    fails.append("no closure for the m at frame 274: jaw %s" % jaw[268:280])
if max(jaw[200:256]) >= max(speech):
    fails.append("the jaw moves as much before the line as during it")
if abs(jaw[-1]) > 40:
    fails.append("the mouth is not at rest at the end: jaw %d" % jaw[-1])
for f in fails:
    print("FAIL:", f)
print("demo check: %d frames, %d blinks, %d saccades, jaw max %d while speaking, %s" % (
    len(rows), blinks, jumps, max(speech), "FAILED" if fails else "ok"))
sys.exit(1 if fails else 0)
