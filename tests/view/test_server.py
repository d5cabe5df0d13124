#!/usr/bin/env python3
# SPDX-License-Identifier: Zlib
"""The live view server without a browser: raw sockets against `pepfap view`.

    test_server.py BUILD_DIR WORK_DIR

Checks: loopback only by default (and --bind is honoured), only its own paths (404 otherwise),
malformed and oversized requests get 400 and the server goes on, other methods 405, a bounded
number of clients (503 past --max-clients), no crash when a page vanishes mid-write, a slow page
gets the newest frame and not a backlog, a page that connects late starts at the current frame,
which is the sender's last frame, and the command line (exit codes, messages).
Every wait is bounded; the server is always killed at the end (only the process this started).
"""
import json
import os
import re
import signal
import socket
import struct
import subprocess
import sys
import threading
import time

BUILD, WORK = sys.argv[1], sys.argv[2]
# `timeout` ends a stuck run with SIGTERM: exit through the finally blocks, which kill what this
# script started.
signal.signal(signal.SIGTERM, lambda *_: sys.exit("test-view: stopped by SIGTERM"))
TOOL = os.path.join(BUILD, "pepfap")
FAILURES = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        FAILURES.append(what)
    return cond


def start_view(args, stdin=subprocess.PIPE):
    err = open(os.path.join(WORK, "view.err"), "w+")
    p = subprocess.Popen([TOOL, "view", "--port", "0"] + args, stdin=stdin, stdout=subprocess.DEVNULL,
                         stderr=err)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        err.seek(0)
        m = re.search(r"live view at http://([0-9.]+|\[[0-9a-f:]+\]):(\d+)/", err.read())
        if m:
            return p, err, m.group(1).strip("[]"), int(m.group(2))
        if p.poll() is not None:
            break
        time.sleep(0.05)
    p.kill()
    raise RuntimeError("pepfap view did not print its URL")


def request(port, raw, timeout=5.0, host="127.0.0.1"):
    """Sends raw bytes, returns everything the server sends back until it closes."""
    s = socket.create_connection((host, port), timeout=timeout)
    try:
        s.sendall(raw)
        data = b""
        while True:
            try:
                chunk = s.recv(65536)
            except ConnectionResetError:
                break
            if not chunk:
                break
            data += chunk
        return data
    finally:
        s.close()


def status_of(reply):
    m = re.match(rb"HTTP/1\.1 (\d{3}) ", reply)
    return int(m.group(1)) if m else None


def get(port, path):
    return request(port, f"GET {path} HTTP/1.1\r\nHost: x\r\n\r\n".encode())


def listen_addr(port):
    """Local address of the listening socket on port, from /proc/net/tcp (IPv4)."""
    with open("/proc/net/tcp") as f:
        for line in f.readlines()[1:]:
            fields = line.split()
            addr, p = fields[1].split(":")
            if int(p, 16) == port and fields[3] == "0A":
                return socket.inet_ntoa(struct.pack("<I", int(addr, 16)))
    return None


class Sse:
    """An event-stream client: reads events as {"event": name, "data": parsed JSON}."""

    def __init__(self, port, rcvbuf=None):
        self.s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        if rcvbuf:
            self.s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        self.s.settimeout(5)
        for attempt in range(50):  # a server that is still starting (bounded: 5 s)
            try:
                self.s.connect(("127.0.0.1", port))
                break
            except ConnectionRefusedError:
                if attempt == 49:
                    raise
                self.s.close()
                self.s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
                if rcvbuf:
                    self.s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
                self.s.settimeout(5)
                time.sleep(0.1)
        self.s.sendall(b"GET /events HTTP/1.1\r\nHost: x\r\nAccept: text/event-stream\r\n\r\n")
        self.buf = b""

    def head(self):
        while b"\r\n\r\n" not in self.buf:
            self._fill(5)
        head, self.buf = self.buf.split(b"\r\n\r\n", 1)
        return head.decode("latin-1")

    def _fill(self, timeout):
        self.s.settimeout(timeout)
        chunk = self.s.recv(65536)
        if not chunk:
            raise EOFError("stream closed")
        self.buf += chunk

    def events(self, timeout, until_seq=None, max_time=15.0):
        """The events that arrive until a frame numbered until_seq (or later) has come, timeout
        seconds pass without a byte, or max_time seconds in all."""
        out = []
        deadline = time.monotonic() + max_time
        while True:
            while b"\n\n" in self.buf:
                block, self.buf = self.buf.split(b"\n\n", 1)
                ev = {"event": "message"}
                for line in block.decode().split("\n"):
                    if line.startswith("event: "):
                        ev["event"] = line[7:]
                    elif line.startswith("data: "):
                        ev["data"] = json.loads(line[6:])
                if "data" in ev:
                    out.append(ev)
                    if until_seq is not None and ev["event"] == "frame" and ev["data"].get("seq", 0) >= until_seq:
                        return out
            if time.monotonic() > deadline:
                return out
            try:
                self._fill(timeout)
            except (socket.timeout, EOFError):
                return out

    def close(self):
        self.s.close()


def frames_of(events):
    return [e["data"] for e in events if e["event"] == "frame" and "v" in e["data"]]


def sent_frames(path):
    """(mask bits, values) of every frame of a .fap file as the sender dumped it."""
    lines = [l for l in open(path).read().split("\n") if l and not l.startswith("#")]
    out = []
    for k in range(1, len(lines) - 1, 2):
        mask = [int(t) for t in lines[k].split()]
        vals = [int(t) for t in lines[k + 1].split()[1:]]
        it = iter(vals)
        out.append({n + 1: next(it) for n in range(68) if mask[n]})
    return out


def shown(frame):
    """{FAP: value} of a frame event, by the .fap rule (mask bit set or value not 0)."""
    return {n: frame["v"][n - 1] for n in range(3, 69)
            if (frame["m"][(n - 1) >> 3] >> ((n - 1) & 7)) & 1 or frame["v"][n - 1] != 0}


def main():
    demo = os.path.join(WORK, "demo.fba")
    dump = os.path.join(WORK, "demo_sent.fap")
    with open(demo, "wb") as f:
        subprocess.run([os.path.join(BUILD, "serial_demo"), "--fast", "--dump", dump], stdout=f,
                       stderr=subprocess.DEVNULL, check=True, timeout=60)
    sent = sent_frames(dump)
    check(len(sent) > 200, f"the demo sender dumped {len(sent)} frames")

    p, err, host, port = start_view(["-", "--max-clients", "5"])
    try:
        check(host == "127.0.0.1", f"the URL names the loopback address ({host})")
        check(listen_addr(port) == "127.0.0.1", f"loopback only by default (/proc/net/tcp: {listen_addr(port)})")

        r = get(port, "/")
        check(status_of(r) == 200 and b"text/html" in r.split(b"\r\n\r\n")[0] and b"pepfap live view" in r,
              "GET / is the page")
        r = get(port, "/frame")
        check(status_of(r) == 200 and r.split(b"\r\n\r\n", 1)[1].strip() == b"null", "GET /frame before any frame: null")
        for path in ["/nope", "/events/x", "/index.htm", "/../etc/passwd", "/frame/"]:
            check(status_of(get(port, path)) == 404, f"GET {path}: 404")
        check(status_of(request(port, b"POST / HTTP/1.1\r\nContent-Length: 0\r\n\r\n")) == 405, "POST /: 405")
        r = request(port, b"HEAD / HTTP/1.1\r\n\r\n")
        check(status_of(r) == 200 and r.endswith(b"\r\n\r\n"), "HEAD /: the header only")
        bad = [b"HELLO\r\n\r\n", b"GET / HTTP/9.9\r\n\r\n", b"GET nopath HTTP/1.1\r\n\r\n",
               b"GET  / HTTP/1.1\r\n\r\n", b"get / HTTP/1.1\r\n\r\n", b"GET /a\x01b HTTP/1.1\r\n\r\n",
               b"GET / HTTP/1.1\x00\r\n\r\n", b"\r\n\r\n", b"GET / HTTP/1.1 extra\r\n\r\n"]
        for raw in bad:
            check(status_of(request(port, raw)) == 400, f"malformed request {raw[:24]!r}: 400")
        big = b"GET / HTTP/1.1\r\nX-Pad: " + b"a" * 20000 + b"\r\n\r\n"
        check(status_of(request(port, big)) == 400, "a 20 KB request: 400")
        r = request(port, b"GET /" + b"b" * 5000 + b" HTTP/1.1\r\n\r\n")
        check(status_of(r) == 400, "a 5 KB request line: 400")
        check(status_of(get(port, "/")) == 200, "the server goes on after the bad requests")

        # Bounded clients: 5 streams open; a 6th connection is refused with 503.
        streams = [Sse(port) for _ in range(5)]
        heads = [s.head() for s in streams]
        check(all(h.startswith("HTTP/1.1 200") and "text/event-stream" in h for h in heads), "5 event streams open (--max-clients 5)")
        r = b""
        try:
            r = get(port, "/")
        except OSError:
            pass
        check(status_of(r) in (503, None) and status_of(r) != 200, f"a 6th connection is refused ({status_of(r)})")
        streams.pop().close()
        streams.pop().close()
        time.sleep(0.3)
        check(status_of(get(port, "/")) == 200, "after one stream closed, a new connection is served")

        # A slow page: a tiny receive buffer and no reading while the whole demo arrives at once.
        slow = Sse(port, rcvbuf=2048)
        slow.head()
        # A page that vanishes mid-write: a stream that does not read either (its socket
        # buffers fill, an event is left half written), reset in the middle of the stream.
        vanisher = Sse(port, rcvbuf=1024)
        vanisher.head()
        with open(demo, "rb") as f:
            data = f.read()
        # The fast pages read all the time (a thread each); the sender writes frame by frame,
        # 5 ms apart (a 200 fps line): they get every frame, in order, equal to the sender's.
        got = [[] for _ in streams]
        threads = [threading.Thread(target=lambda s=s, g=g: g.extend(frames_of(s.events(5, until_seq=len(sent), max_time=40))))
                   for s, g in zip(streams, got)]
        for t in threads:
            t.start()
        starts = [m.start() for m in re.finditer(b"\x00\x00\x01\xbb", data)] + [len(data)]
        p.stdin.write(data[:starts[0]])
        for a, b in zip(starts, starts[1:]):
            p.stdin.write(data[a:b])
            p.stdin.flush()
            time.sleep(0.005)
            if vanisher and a > len(data) // 2:  # RST instead of FIN: the server's next write fails
                vanisher.s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
                vanisher.close()
                vanisher = None
        for t in threads:
            t.join(timeout=60)
        for k, g in enumerate(got):
            ok = [shown(fr) for fr in g] == sent and [fr["seq"] for fr in g] == list(range(1, len(sent) + 1))
            check(ok, f"fast stream {k}: {len(g)} frames, all equal to the sender's, in order")
        check(p.poll() is None, "the server is alive after a page vanished mid-write")
        # The slow page now reads: a bounded backlog, and it ends on the newest frame.
        sf = frames_of(slow.events(3, until_seq=len(sent)))
        check(len(sf) > 0 and sf[-1]["seq"] == len(sent) and shown(sf[-1]) == sent[-1],
              f"the slow page ends on the newest frame (seq {sf[-1]['seq'] if sf else None})")
        check(len(sf) < len(sent) // 2, f"the slow page got {len(sf)} of {len(sent)} frames, not a backlog")
        check(sf and sf[-1]["st"]["dropped"] > 0 and sf[-1]["st"]["dropped"] + len(sf) >= len(sent) - 1,
              f"the frames it missed are counted as dropped for it ({sf[-1]['st']['dropped'] if sf else None})")

        # The stream has ended (stdin closed); a page that connects now starts at the current frame.
        p.stdin.close()
        for x in streams + [slow]:
            x.close()
        time.sleep(0.3)
        late = Sse(port)
        late.head()
        lf = frames_of(late.events(3, until_seq=1))
        check(len(lf) == 1 and lf[0]["seq"] == len(sent) and shown(lf[0]) == sent[-1],
              "a page that connects late gets the current (last) frame at once")
        st = lf[0]["st"] if lf else {}
        check(st.get("state") == "ended" and st.get("errors") == 0 and st.get("frames") == len(sent),
              f"its status: ended, 0 errors, {st.get('frames')} frames")
        r = get(port, "/frame").split(b"\r\n\r\n", 1)[1]
        check(shown(json.loads(r)) == sent[-1], "GET /frame: the current frame")
        late.close()
        p.send_signal(signal.SIGTERM)
        rc = p.wait(timeout=10)
        check(rc == 0, f"SIGTERM: exit status 0 ({rc})")
        err.seek(0)
        summary = err.read()
        m = re.search(r"bad (\d+) not_found (\d+) refused (\d+) vanished (\d+)", summary)
        check(m and int(m.group(1)) == len(bad) + 3 and int(m.group(2)) == 5,
              f"the summary counts the bad requests and the 404s ({m.group(0) if m else summary!r})")
        check(m and int(m.group(3)) >= 1, "the summary counts the refused connection")
        check(m and int(m.group(4)) >= 1, "the summary counts the page that vanished mid-write")
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()

    # --bind: another address when asked.
    p, err, host, port = start_view(["-", "--bind", "0.0.0.0"], stdin=subprocess.DEVNULL)
    try:
        check(listen_addr(port) == "0.0.0.0", "--bind 0.0.0.0 listens on every interface")
        # A client that stops in the middle of its request: the (single-threaded) server goes on
        # serving the others, and drops it after its 5 s request timeout.
        stalled = socket.create_connection(("127.0.0.1", port), timeout=5)
        stalled.sendall(b"GET / HT")
        t_stalled = time.monotonic()
        time.sleep(0.2)
        check(status_of(get(port, "/frame")) == 200, "a stalled request does not hold up the others")
        stalled.settimeout(max(0.1, t_stalled + 20 - time.monotonic()))
        try:
            closed = stalled.recv(1024) == b""
        except socket.timeout:
            closed = False
        except ConnectionResetError:
            closed = True
        stalled.close()
        check(closed and time.monotonic() - t_stalled >= 4.5,
              f"the stalled request is dropped after its timeout ({time.monotonic() - t_stalled:.1f} s)")
    finally:
        p.kill()
        p.wait()

    # A .fap file plays at its frame rate (from the first page on): 25 frames at 25 fps take
    # about a second; only the lower bound is checked (a loaded machine is only slower).
    fap = os.path.join(WORK, "short.fap")
    with open(fap, "w") as f:
        text = open(dump).read().split("\n")
        head = text[0].split()
        f.write(f"{head[0]} {head[1]} {head[2]} 25\n" + "\n".join(text[1:51]) + "\n")
    p, err, host, port = start_view([fap, "--linger", "1"], stdin=subprocess.DEVNULL)
    try:
        s = Sse(port)
        s.head()
        t0 = time.monotonic()
        ff = []
        while len(ff) < 25 and time.monotonic() - t0 < 20:
            ff += frames_of(s.events(2, until_seq=len(ff) + 1, max_time=2))
        dt = time.monotonic() - t0
        check([shown(x) for x in ff] == sent[:25], f"the .fap file plays its 25 frames ({len(ff)})")
        check(dt >= 24 / 25 * 0.9, f"at its frame rate: 25 frames at 25 fps took {dt:.2f} s (>= 0.86 s)")
        check([x["t"] for x in ff] == [40 * k for k in range(25)], "with their times, 40 ms apart")
        s.close()
        rc = p.wait(timeout=10)
        check(rc == 0, f"after the file and --linger 1, exit 0 ({rc})")
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()

    # A .fba file with --ends (a file is decoded ahead: its end code must not stop it before it
    # plays), -o and --now: every frame, equal to the sender's.
    short_fba, short_dump, short_out = (os.path.join(WORK, n) for n in ("s.fba", "s_sent.fap", "s_got.fap"))
    with open(short_fba, "wb") as f:
        subprocess.run([os.path.join(BUILD, "serial_demo"), "--fast", "--frames", "10", "--dump", short_dump],
                       stdout=f, stderr=subprocess.DEVNULL, check=True, timeout=60)
    r = subprocess.run([TOOL, "view", short_fba, "--port", "0", "--now", "--ends", "1", "--linger", "0.1",
                        "-o", short_out], capture_output=True, timeout=30)
    check(r.returncode == 0, f"view FILE.fba --now --ends 1 -o: exit 0 ({r.returncode})")
    r = subprocess.run([os.path.join(BUILD, "e2e", "fapcheck"), short_out, short_dump, "--expect-all"],
                       capture_output=True, timeout=20)
    check(r.returncode == 0, "view FILE.fba -o: all 10 frames played, equal to the sender's")

    # The command line.
    def run(args, stdin=subprocess.DEVNULL):
        r = subprocess.run([TOOL] + args, stdin=stdin, capture_output=True, text=True, timeout=20)
        return r.returncode, r.stderr

    rc, e = run(["view", "--help"])
    check(rc == 0, "view --help: exit 0")
    for bad_args in [["view", "--port", "65536"], ["view", "--port", "x"], ["view", "--bogus"],
                     ["view", "a", "b"], ["view", "--max-clients", "0"], ["view", "--linger", "-1"],
                     ["view", "--baud", "123"]]:
        rc, e = run(bad_args)
        check(rc == 2 and e.count("\n") == 1 and e.startswith("pepfap view: "),
              f"pepfap {' '.join(bad_args)}: exit 2, one line 'pepfap view: ...' ({rc}, {e.strip()!r})")
    rc, e = run(["listen", "-", "--view", "--bogus"])
    check(rc == 2 and e.startswith("pepfap listen: "), f"listen --view --bogus: exit 2 ({rc}, {e.strip()!r})")
    rc, e = run(["view", "/nonexistent/tty"])
    check(rc == 1 and e.startswith("pepfap view: cannot open /nonexistent/tty: "), f"a missing device: exit 1 ({e.strip()!r})")
    rc, e = run(["view", "-", "--bind", "not-an-address"])
    check(rc == 1 and e.startswith("pepfap view: bad address"), f"a bad --bind: exit 1 ({e.strip()!r})")
    blocker = socket.socket()
    blocker.bind(("127.0.0.1", 0))
    blocker.listen(1)
    rc, e = run(["view", "-", "--port", str(blocker.getsockname()[1])])
    blocker.close()
    check(rc == 1 and "cannot listen on 127.0.0.1 port" in e, f"a port in use: exit 1 ({e.strip()!r})")
    # listen --view: the listen defaults (stops at the end of its input, writes -o).
    out = os.path.join(WORK, "listen_view.fap")
    r = subprocess.run([TOOL, "listen", "-", "--view", "--port", "0", "--quiet", "-o", out],
                       input=open(demo, "rb").read(), capture_output=True, timeout=20)
    rc, e = r.returncode, r.stderr.decode()
    check(rc == 0 and "live view at http://127.0.0.1:" in e, f"cat demo.fba | listen - --view: exit 0 ({rc})")
    r = subprocess.run([os.path.join(BUILD, "e2e", "fapcheck"), out, dump, "--expect-all"], capture_output=True, timeout=20)
    check(r.returncode == 0, "listen --view -o: every frame, equal to the sender's")

    # make demo VIEW=1 (examples/serial_demo/run_demo.sh with VIEW): the URL is printed before
    # the sender starts, and a page open at that URL sees the whole demo.
    blocker = socket.socket()
    blocker.bind(("127.0.0.1", 0))
    free_port = blocker.getsockname()[1]
    blocker.close()
    env = dict(os.environ, DEMO_VIEW_WAIT="2", DEMO_VIEW_LINGER="2")
    demo_out = open(os.path.join(WORK, "demo.out"), "w+")
    d = subprocess.Popen(["sh", "examples/serial_demo/run_demo.sh", BUILD, "115200", "1", "", "", "1", str(free_port)],
                         stdout=demo_out, stderr=subprocess.STDOUT, env=env)
    try:
        url = f"http://127.0.0.1:{free_port}/"
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            demo_out.seek(0)
            if f"make demo: live view at {url}" in demo_out.read():
                break
            time.sleep(0.05)
        s = Sse(free_port)
        s.head()
        df = frames_of(s.events(5, until_seq=len(sent), max_time=40))
        s.close()
        check([shown(x) for x in df] == sent, f"make demo VIEW=1: the page at {url} sees all {len(df)} demo frames")
        check(d.wait(timeout=60) == 0, "make demo VIEW=1: the demo ends (exit 0)")
    finally:
        if d.poll() is None:  # SIGTERM: run_demo.sh's trap stops its ptylink and listener
            d.terminate()
            try:
                d.wait(timeout=10)
            except subprocess.TimeoutExpired:
                d.kill()
                d.wait()

    if FAILURES:
        print(f"test-view (server): {len(FAILURES)} FAILED")
        sys.exit(1)
    print("test-view (server): all passed")


main()
