#!/usr/bin/env python3
# SPDX-License-Identifier: Zlib
"""The live view in a real browser (headless Chromium over the DevTools protocol).

    test_page.py BUILD_DIR WORK_DIR SCREENSHOT

The demo sender -> a pty pair at 115200 baud (build/e2e/ptylink) -> `pepfap view` on the far
end -> the page. Checks:
  - paced stream (25 fps): every frame the page reports equals the one the sender dumped
    (--dump), in order, none missing (fapcheck --expect-all on the page's frames as a .fap);
  - the 2-D face canvas: its pixels change when the frame changes and stay the same when the
    frame does not (the page hashes the canvas after each draw);
  - a burst (the sender unpaced, as fast as the line goes): the page ends on the newest frame,
    face, caption and FAP table;
  - the serial side goes away and comes back: the page goes on with the new frames;
  - the page's event stream reconnects: it picks up at the current frame (also by itself,
    when the server went away and another one comes up on the port).
Leaves SCREENSHOT (the page during the paced run). Every wait is bounded; what this starts is
killed at the end (by process id).
"""
import json
import os
import re
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "editor"))
from cdp import Browser  # noqa: E402

BUILD, WORK, SHOT = sys.argv[1], sys.argv[2], sys.argv[3]
# `timeout` ends a stuck run with SIGTERM: exit through the finally blocks, which kill what this
# script started.
signal.signal(signal.SIGTERM, lambda *_: sys.exit("test-view: stopped by SIGTERM"))
TOOL = os.path.join(BUILD, "pepfap")
FAILURES = []
procs = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        FAILURES.append(what)
    return cond


def start_link():
    out = open(os.path.join(WORK, "link.out"), "w+")
    p = subprocess.Popen([os.path.join(BUILD, "e2e", "ptylink"), os.path.join(WORK, "ttyA"),
                          os.path.join(WORK, "ttyB"), "--baud", "115200"], stdout=out,
                         stderr=open(os.path.join(WORK, "link.err"), "a"))
    procs.append(p)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        out.seek(0)
        if "ready" in out.read():
            return p
        time.sleep(0.05)
    raise RuntimeError("ptylink did not start")


def send(args, dump):
    subprocess.run([os.path.join(BUILD, "serial_demo"), os.path.join(WORK, "ttyA"), "--baud", "115200",
                    "--dump", dump] + args, check=True, timeout=120, stderr=subprocess.DEVNULL)


def sent_frames(path):
    lines = [l for l in open(path).read().split("\n") if l and not l.startswith("#")]
    out = []
    for k in range(1, len(lines) - 1, 2):
        mask = [int(t) for t in lines[k].split()]
        vals = iter(int(t) for t in lines[k + 1].split()[1:])
        out.append({n + 1: next(vals) for n in range(68) if mask[n]})
    return out


def shown(frame):
    """{FAP: value} by the .fap rule (mask bit set or value not 0), as the page shows it."""
    return {n: frame["v"][n - 1] for n in range(3, 69)
            if (frame["m"][(n - 1) >> 3] >> ((n - 1) & 7)) & 1 or frame["v"][n - 1] != 0}


def write_fap(path, frames):
    """The page's frames as a .fap file (written here, independently of the tool's writer)."""
    with open(path, "w") as f:
        f.write(f"2.1 page 25 {len(frames)}\n")
        for k, fr in enumerate(frames):
            d = shown(fr)
            f.write(" ".join("1" if n in d else "0" for n in range(1, 69)) + "\n")
            f.write(" ".join([str(k)] + [str(d[n]) for n in sorted(d)]) + "\n")


def page_log(b, start):
    return b.eval(f"JSON.stringify(pepfapView.log.slice({start}))")


def main():
    start_link()
    err = open(os.path.join(WORK, "view.err"), "w+")
    view = subprocess.Popen([TOOL, "view", os.path.join(WORK, "ttyB"), "--baud", "115200", "--port", "0"],
                            stdout=subprocess.DEVNULL, stderr=err)
    procs.append(view)
    url = None
    deadline = time.monotonic() + 10
    while not url and time.monotonic() < deadline:
        err.seek(0)
        m = re.search(r"http://127\.0\.0\.1:\d+/", err.read())
        url = m.group(0) if m else None
        time.sleep(0.05)
    if not url:
        raise RuntimeError("pepfap view printed no URL")

    with Browser(width=1400, height=900, timeout=30) as b:
        b.call("Page.navigate", url=url + "?log")  # ?log: the page keeps every frame
        b.wait_for("window.pepfapView && pepfapView.ready && pepfapView.connected", "the page to connect")
        check(b.eval("document.querySelectorAll('#fap-table tbody tr').length") == 66, "the FAP table has FAPs 3..68")
        b.eval("pepfapView.probe = true")

        # 1. paced: 150 frames at 25 fps.
        sent1 = os.path.join(WORK, "sent1.fap")
        send(["--frames", "150"], sent1)
        s1 = sent_frames(sent1)
        b.wait_for(f"pepfapView.shown && pepfapView.shown.seq >= {len(s1)}", "the last paced frame on the page")
        log1 = json.loads(page_log(b, 0))
        check([f["seq"] for f in log1] == list(range(1, len(s1) + 1)), f"the page received all {len(s1)} frames, in order")
        check([shown(f) for f in log1] == s1, "every frame the page reports equals the sender's")
        got1 = os.path.join(WORK, "page1.fap")
        write_fap(got1, log1)
        r = subprocess.run([os.path.join(BUILD, "e2e", "fapcheck"), got1, sent1, "--expect-all"],
                           capture_output=True, text=True, timeout=30)
        check(r.returncode == 0, "fapcheck --expect-all on the page's frames: " + r.stdout.strip().split("\n")[0])
        probes = json.loads(b.eval("JSON.stringify(pepfapView.probes)"))
        b.eval("pepfapView.probe = false")
        by_seq = {f["seq"]: shown(f) for f in log1}
        has3d = b.eval("pepfapView.has3d")
        print(f"  the page drew {len(probes)} of {len(s1)} paced frames (with the canvas hashes; headless, no GPU)")
        for key, name in [("h2", "2-D face")] + ([("h3", "3-D head")] if has3d else []):
            same = diff = same_bad = diff_bad = 0
            for p, q in zip(probes, probes[1:]):
                if p["seq"] not in by_seq or q["seq"] not in by_seq:
                    continue
                a, c = by_seq[p["seq"]], by_seq[q["seq"]]
                if a == c:
                    same += 1
                    same_bad += p[key] != q[key]
                elif sum(abs(a.get(n, 0) - c.get(n, 0)) for n in set(a) | set(c)) >= 20:
                    diff += 1
                    diff_bad += p[key] == q[key]
            check(same >= 3 and same_bad == 0, f"{name}: the canvas stays the same when the face does not move ({same} pairs, {same_bad} changed)")
            check(diff >= 8 and diff_bad == 0, f"{name}: the canvas changes when the face moves ({diff} pairs, {diff_bad} unchanged)")
        if not has3d:
            print("  NOTE: this build has no 3-D head (face3d/): only the 2-D canvas was checked")

        # 2. a burst: the whole demo as fast as the line goes.
        sent2 = os.path.join(WORK, "sent2.fap")
        before = len(log1)
        send(["--fast"], sent2)
        s2 = sent_frames(sent2)
        total = before + len(s2)
        b.wait_for(f"pepfapView.shown && pepfapView.shown.seq >= {total}", "the newest frame after the burst")
        time.sleep(0.3)
        st = json.loads(b.eval("JSON.stringify(pepfapView.status)"))
        cur = json.loads(b.eval("JSON.stringify(pepfapView.shown)"))
        check(st["frames"] == total and cur["seq"] == total, f"after the burst the page shows the newest frame ({cur['seq']} of {total})")
        check(shown(cur) == s2[-1], "... equal to the sender's last frame")
        table = json.loads(b.eval("""JSON.stringify([...document.querySelectorAll('#fap-table tbody tr')]
            .map(tr => [Number(tr.id.slice(4)), tr.cells[2].textContent]))"""))
        want = {n: str(v) for n, v in s2[-1].items() if n >= 3}
        check({n: t for n, t in table if t != ""} == want, "... and so is the FAP table")
        check(str(cur["n"]) in b.eval("document.getElementById('frame-caption').textContent"), "... and the caption")
        log2 = json.loads(page_log(b, before))
        check(all(shown(f) == s2[f["seq"] - before - 1] for f in log2), f"every burst frame the page got equals the sender's ({len(log2)} of {len(s2)})")

        # 3. the serial side goes away and comes back.
        link = procs[0]
        link.send_signal(signal.SIGUSR1)
        link.wait(timeout=30)
        procs.remove(link)
        start_link()
        sent3 = os.path.join(WORK, "sent3.fap")
        send(["--frames", "40"], sent3)
        s3 = sent_frames(sent3)
        total3 = total + len(s3)
        b.wait_for(f"pepfapView.shown && pepfapView.shown.seq >= {total3}", "the frames after the device came back")
        log3 = [f for f in json.loads(page_log(b, before)) if f["seq"] > total]
        check([shown(f) for f in log3] == s3, f"after the device came back: all {len(s3)} new frames, equal to the sender's")
        b.wait_for("pepfapView.status.disconnects >= 1", "the disconnect in the status", timeout=5)
        check(True, "the status counts the disconnect")

        # 4. the page's event stream reconnects: it starts again at the current frame.
        n_before = b.eval("pepfapView.log.length")
        b.eval("pepfapView.reconnect()")
        b.wait_for(f"pepfapView.connected && pepfapView.log.length > {n_before}", "the page to reconnect", timeout=10)
        last = json.loads(b.eval("JSON.stringify(pepfapView.log[pepfapView.log.length - 1])"))
        check(last["seq"] == total3 and shown(last) == s3[-1], "after a reconnect the page starts at the current frame")

        # 5. the screenshot: replay a stretch of the paced run (joy .. surprise) for a face that shows something.
        sent4 = os.path.join(WORK, "sent4.fap")
        send(["--frames", "70"], sent4)
        b.wait_for(f"pepfapView.shown && pepfapView.shown.seq >= {total3 + 70}", "the screenshot frames")
        time.sleep(0.3)
        b.screenshot(SHOT)

        # 6. the server goes away and another one comes up on the same port: EventSource
        # reconnects by itself and the page shows that server's current frame.
        view.send_signal(signal.SIGTERM)
        rc = view.wait(timeout=10)
        procs.remove(view)
        check(rc == 0, f"pepfap view: exit 0 after SIGTERM ({rc})")
        err.seek(0)
        print("  " + "\n  ".join(l for l in err.read().split("\n") if l.startswith("pepfap view: ") and "frames" in l or "latency" in l))
        b.wait_for("!pepfapView.connected", "the page to notice the server is gone", timeout=10)
        demo = subprocess.run([os.path.join(BUILD, "serial_demo"), "--fast", "--frames", "10"], capture_output=True,
                              check=True, timeout=60).stdout
        port = url.rsplit(":", 1)[1].strip("/")
        view2 = subprocess.Popen([TOOL, "view", "-", "--port", port], stdin=subprocess.PIPE,
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        procs.append(view2)
        view2.stdin.write(demo)
        view2.stdin.close()
        b.wait_for("pepfapView.connected && pepfapView.status && pepfapView.status.state === 'ended' && "
                   "pepfapView.shown && pepfapView.shown.seq === 10", "the page to reconnect to the new server", timeout=30)
        cur = json.loads(b.eval("JSON.stringify(pepfapView.shown)"))
        check(shown(cur) == s1[9], "EventSource reconnected by itself to the new server and shows its current frame")
        view2.send_signal(signal.SIGTERM)
        view2.wait(timeout=10)
        procs.remove(view2)


try:
    main()
finally:
    for p in procs:
        if p.poll() is None:
            p.kill()
            p.wait()
if FAILURES:
    print(f"test-view (page): {len(FAILURES)} FAILED")
    sys.exit(1)
print("test-view (page): all passed")
