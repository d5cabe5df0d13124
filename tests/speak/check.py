# SPDX-License-Identifier: Zlib
"""Checks a `pepfap speak` PEP track against espeak-ng's own phoneme times (es_phonemes output)
and its .wav against `espeak-ng -w` and the track's length.

usage: check.py TRACK.pep PHONEMES.txt SPEAK.wav ESPEAK_CLI.wav
"""
import sys
import wave

track, phon, wav, cli = sys.argv[1:5]
fps = None
frames = []
for line in open(track):
    if line.startswith("# pepfap PEP track 1: fps "):
        fps = int(line.split()[-1])
    if line.startswith("frame "):
        v = [float(x) for x in line.split()[1:]]
        assert len(v) == 18, line
        frames.append({"3.1": v[12], "3.2": v[13], "4.1": v[16], "brow": v[0]})
assert fps, "no fps in the track header"
ph = []
for line in open(phon):
    a, b = line.split()[:2]
    if a == "samples":
        continue
    ph.append((int(a), b))
fails = []
n_bilabial = n_vowel = 0
for i, (ms, name) in enumerate(ph):
    f = round(ms * fps / 1000.0)
    win = [k for k in (f - 1, f, f + 1) if 0 <= k < len(frames)]
    if name[0] in "pbm":
        n_bilabial += 1
        # the lips closed (3.1 <= -0.5) within one frame of the phoneme's time
        if not any(frames[k]["3.1"] <= -0.5 for k in win):
            fails.append("%s at %d ms (frame %d): lips not closed in frames %s: %s" % (
                name, ms, f, win, [frames[k]["3.1"] for k in win]))
    if name[0] in "aA":
        n_vowel += 1
        # the jaw open (4.1 >= 0.4) and the lips apart within one frame
        if not any(frames[k]["4.1"] >= 0.4 and frames[k]["3.1"] > 0.2 for k in win):
            fails.append("%s at %d ms (frame %d): jaw not open in frames %s: %s" % (
                name, ms, f, win, [frames[k]["4.1"] for k in win]))
if n_bilabial < 4 or n_vowel < 4:
    fails.append("espeak-ng gave %d bilabials and %d open vowels for 'papa mama'" % (n_bilabial, n_vowel))
last = frames[-1]
if not (abs(last["3.1"]) <= 0.02 and abs(last["4.1"]) <= 0.02):
    fails.append("the mouth is not closed at the end: 3.1 %g 4.1 %g" % (last["3.1"], last["4.1"]))
w, c = wave.open(wav), wave.open(cli)
rate = w.getframerate()
wav_s = w.getnframes() / float(rate)
anim_s = len(frames) / float(fps)
if abs(wav_s - anim_s) > 1.0 / fps:
    fails.append("wav %.3f s, animation %.3f s: more than a frame apart" % (wav_s, anim_s))
x, y = w.readframes(w.getnframes()), c.readframes(c.getnframes())
if c.getframerate() != rate or x[:len(y)] != y or any(x[len(y):]):
    fails.append("the .wav is not espeak-ng -w's audio (padded with silence)")
if len(x) < len(y):
    fails.append("the .wav is shorter than espeak-ng's")
for f in fails:
    print("FAIL:", f)
print("speak check: %d frames at %d fps, wav %.3f s, %d bilabials, %d open vowels, %s" % (
    len(frames), fps, wav_s, n_bilabial, n_vowel, "FAILED" if fails else "ok"))
sys.exit(1 if fails else 0)
