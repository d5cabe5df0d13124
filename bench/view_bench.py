#!/usr/bin/env python3
# SPDX-License-Identifier: Zlib
"""Benchmark of the live view (make bench-view; not a test: it reports, it does not judge).

    view_bench.py BUILD_DIR OUT.txt

1. Latency, serial side -> page socket. A pty pair (os.openpty, raw); `pepfap view` reads the
   slave; one SSE client (a socket here) reads /events. The demo stream (serial_demo --fast) is
   written into the master one frame per write, 20 ms apart (50 fps); for each frame the time
   from the write of its last byte returning to the event with its number arriving at the client
   is recorded. The server also reports its own figure (read() that brought the last byte ->
   the event's last byte written to the socket) in its summary.
2. Frames per second the page draws: headless Chromium on a .fap file of the demo with its
   frame rate set to 200 fps (the page then draws as fast as it can; the server gives it the
   newest frame): draws per second over the run, with the 3-D head and with ?no3d (2-D alone),
   and at the demo's own 25 fps.
"""
import json
import os
import re
import signal
import socket
import statistics
import subprocess
import sys
import time
import tty

BUILD, OUT = sys.argv[1], sys.argv[2]
TOOL = os.path.join(BUILD, "pepfap")
lines = []


def say(text):
    print(text)
    lines.append(text)


def start_view(args):
    err = open(os.path.join(BUILD, "bench-view.err"), "w+")
    p = subprocess.Popen([TOOL, "view", "--port", "0"] + args, stdin=subprocess.DEVNULL,
                         stdout=subprocess.DEVNULL, stderr=err)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        err.seek(0)
        m = re.search(r"http://127\.0\.0\.1:(\d+)/", err.read())
        if m:
            return p, err, int(m.group(1))
        time.sleep(0.02)
    p.kill()
    raise RuntimeError("no URL")


def latency(demo):
    master, slave = os.openpty()
    tty.setraw(slave)
    path = os.ttyname(slave)
    p, err, port = start_view([path])
    try:
        s = socket.create_connection(("127.0.0.1", port), timeout=5)
        s.sendall(b"GET /events HTTP/1.1\r\n\r\n")
        buf = b""
        starts = [m.start() for m in re.finditer(b"\x00\x00\x01\xbb", demo)] + [len(demo)]
        os.write(master, demo[:starts[0]])
        lat, late = [], 0
        for k, (a, b) in enumerate(zip(starts, starts[1:])):
            time.sleep(0.02)
            os.write(master, demo[a:b])
            t0 = time.perf_counter()
            want = f'"seq":{k + 1},'.encode()
            deadline = t0 + 0.5
            got = None
            while got is None and time.perf_counter() < deadline:
                s.settimeout(max(0.001, deadline - time.perf_counter()))
                try:
                    chunk = s.recv(65536)
                except socket.timeout:
                    break
                t1 = time.perf_counter()
                buf += chunk
                while b"\n\n" in buf:
                    ev, buf = buf.split(b"\n\n", 1)
                    if want in ev:
                        got = t1
            if got is None:
                late += 1
            else:
                lat.append((got - t0) * 1e6)
        s.close()
        p.send_signal(signal.SIGTERM)
        p.wait(timeout=10)
        err.seek(0)
        m = re.search(r"latency_us mean ([0-9.]+) max ([0-9.]+) n (\d+)", err.read())
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        os.close(master)
        os.close(slave)
    lat.sort()
    q = lambda f: lat[min(len(lat) - 1, int(f * len(lat)))]
    say(f"VIEW latency_external frames={len(lat)} not_in_500ms={late} p50_us={q(0.5):.0f} p90_us={q(0.9):.0f} "
        f"p99_us={q(0.99):.0f} max_us={lat[-1]:.0f} (pty write of the frame's last byte -> event at an SSE socket client)")
    if m:
        say(f"VIEW latency_server mean_us={float(m.group(1)):.1f} max_us={float(m.group(2)):.1f} n={m.group(3)} "
            "(read() with the frame's last byte -> the event's last byte written to the socket)")


def page_fps(fap, query, seconds, label):
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "editor"))
    from cdp import Browser
    p, err, port = start_view([fap, "--loop"])
    try:
        with Browser(width=1400, height=900, timeout=30) as b:
            b.call("Page.navigate", url=f"http://127.0.0.1:{port}/{query}")
            b.wait_for("window.pepfapView && pepfapView.ready && pepfapView.draws > 5", "the page to draw", timeout=30)
            d0, f0, t0 = b.eval("pepfapView.draws"), b.eval("pepfapView.received"), time.monotonic()
            time.sleep(seconds)
            d1, f1, t1 = b.eval("pepfapView.draws"), b.eval("pepfapView.received"), time.monotonic()
            has3d = b.eval("pepfapView.has3d")
        say(f"VIEW page_fps {label} 3d={int(bool(has3d))} drawn_per_s={(d1 - d0) / (t1 - t0):.1f} "
            f"received_per_s={(f1 - f0) / (t1 - t0):.1f} seconds={t1 - t0:.1f}")
    finally:
        p.kill()
        p.wait()


def main():
    dump = os.path.join(BUILD, "bench-view-demo.fap")
    demo = subprocess.run([os.path.join(BUILD, "serial_demo"), "--fast", "--dump", dump], capture_output=True,
                          check=True, timeout=60).stdout
    latency(demo)
    try:
        subprocess.run(["chromium", "--version"], capture_output=True, timeout=30, check=True)
    except (OSError, subprocess.SubprocessError):
        say("VIEW page_fps n/a (no chromium)")
        return
    text = open(dump).read().split("\n")
    head = text[0].split()
    fast = os.path.join(BUILD, "bench-view-200fps.fap")
    with open(fast, "w") as f:
        f.write(f"{head[0]} {head[1]} 200 {head[3]}\n" + "\n".join(text[1:]))
    page_fps(fast, "", 8, "stream=200fps")
    page_fps(fast, "?no3d", 8, "stream=200fps")
    page_fps(dump, "", 8, "stream=25fps")
    page_fps(dump, "?no3d", 8, "stream=25fps")


main()
with open(OUT, "w") as f:
    f.write("\n".join(lines) + "\n")
