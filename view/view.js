// SPDX-License-Identifier: Zlib
/*
 * The live view page. The server (pepfap view, tools/pepfap/cmd_view.c) pushes one event per
 * decoded frame on /events: {seq, n, t, intra, m: 9 mask bytes, v: 68 values, st: {status}},
 * and status-only events {st} in between. The page keeps the newest frame and draws it at the
 * display's pace (a burst of frames ends on the newest one; nothing queues up here either).
 * The 2-D face is drawn by the library's own renderer (tools/pepfap/face.c, compiled to
 * WebAssembly for the editor), the 3-D head by face3d/ when this build has it.
 */
'use strict';

const $ = (id) => document.getElementById(id);
const NUM_FAPS = 68;
const LOG_ALL = /[?&]log(=|&|$)/.test(location.search); /* ?log: keep every frame (tests) */
const LOG_MAX = LOG_ALL ? 200000 : 300;  /* else the last few, so a page left open stays small */

let lib = null;            /* the editor's wasm exports (2-D face, FAP names) */
let face3d = null;         /* the 3-D head, or null */
let latest = null;         /* the newest frame event */
let drawnSeq = -1;
let drawing = false, drawQueued = false;
const fapRows = [];        /* index n: {tr, value} */
const drawTimes = [];      /* performance.now() of recent draws, for the drawn fps */
const img = new Image();

/* For tests and benchmarks (tests/view): what arrived, what is shown. */
const view = {
  log: [],                 /* the frame events, {seq, n, t, m, v}: all with ?log, else the last 300 */
  received: 0,             /* frame events received */
  shown: null,             /* the frame on screen: {seq, m, v} */
  draws: 0,
  probe: false,            /* true: hash the canvases after every draw into probes[] */
  probes: [],
  status: null,
  ready: false,
  connected: false,
};
window.pepfapView = view;

function cstr(ptr) {
  const mem = new Uint8Array(lib.memory.buffer);
  let end = ptr;
  while (mem[end]) end++;
  return new TextDecoder().decode(mem.subarray(ptr, end));
}

/* A FAP is in the frame when its mask bit is set or its value is not 0 (the rule of the .fap
 * files `pepfap listen -o` writes: an unmasked FAP holds the decoder's previous value). */
function present(f, n) {
  return ((f.m[(n - 1) >> 3] >> ((n - 1) & 7)) & 1) === 1 || f.v[n - 1] !== 0;
}

function buildFapTable() {
  const body = $('fap-table').tBodies[0];
  for (let n = 3; n <= NUM_FAPS; n++) {
    const tr = body.insertRow();
    tr.id = 'fap-' + n;
    tr.className = 'absent';
    tr.insertCell().textContent = 'F' + n;
    tr.insertCell().textContent = lib ? cstr(lib.ed_fap_name(n)) : '';
    const value = tr.insertCell();
    value.className = 'num';
    value.textContent = '';
    tr.insertCell().textContent = lib ? cstr(lib.ed_fap_unit(n)) : '';
    fapRows[n] = {tr, value, text: ''};
  }
}

function showTable(f) {
  for (let n = 3; n <= NUM_FAPS; n++) {
    const row = fapRows[n];
    const on = present(f, n);
    const text = on ? String(f.v[n - 1]) : '';
    if (text !== row.text) {
      row.value.textContent = text;
      row.text = text;
    }
    const cls = !on ? 'absent' : f.v[n - 1] !== 0 ? 'moved' : '';
    if (row.tr.className !== cls) row.tr.className = cls;
  }
}

function fmt(x, digits) { return typeof x === 'number' ? x.toFixed(digits) : '\u2013'; }

function showStatus(st) {
  view.status = st;
  $('s-frames').textContent = st.frames;
  $('s-stream-fps').textContent = st.stream_fps || '\u2013';
  $('s-fps').textContent = fmt(st.fps, 1);
  $('s-errors').textContent = st.errors;
  $('s-resyncs').textContent = st.resyncs;
  $('s-dropped').textContent = st.dropped;
  $('s-skipped').textContent = st.skipped;
  $('s-lat').textContent = st.lat_ms > 0 ? fmt(st.lat_ms, 3) + ' ms' : '\u2013';
  $('s-lat-avg').textContent = st.lat_avg_ms > 0 ? fmt(st.lat_avg_ms, 3) + ' / ' + fmt(st.lat_max_ms, 3) + ' ms' : '\u2013';
  $('s-disc').textContent = st.disconnects;
  $('s-ends').textContent = st.ends;
  $('s-bytes').textContent = st.bytes;
  $('s-pages').textContent = st.pages;
  const s = $('state');
  s.textContent = st.source + ': ' + st.state;
  s.className = 'pill ' + (st.state === 'receiving' || st.state === 'playing' ? 'ok' : st.state === 'disconnected' ? 'bad' : '');
}

function onEvent(d) {
  if (d.st) showStatus(d.st);
  if (!d.v) return;
  const f = {seq: d.seq, n: d.n, t: d.t, intra: d.intra, m: d.m, v: d.v};
  view.received++;
  view.log.push(f);
  if (view.log.length > LOG_MAX) view.log.shift();
  latest = f;
  queueDraw();
}

/* Draw the newest frame once per display refresh (and soon, when the page is in the background
 * and requestAnimationFrame sleeps). */
function queueDraw() {
  if (drawQueued) return;
  drawQueued = true;
  let done = false;
  const go = () => { if (done) return; done = true; drawQueued = false; draw(); };
  requestAnimationFrame(go);
  setTimeout(go, 100);
}

function hashCanvas(canvas) {
  if (!canvas || !canvas.width) return 0;
  let c2 = canvas;
  if (canvas.getContext && canvas !== $('face2d')) { /* WebGL: copy into a 2-D canvas to read it */
    c2 = document.createElement('canvas');
    c2.width = canvas.width;
    c2.height = canvas.height;
    c2.getContext('2d').drawImage(canvas, 0, 0);
  }
  const data = c2.getContext('2d').getImageData(0, 0, c2.width, c2.height).data;
  let h = 0x811c9dc5;
  for (let i = 0; i < data.length; i += 4) {
    h ^= data[i] | (data[i + 1] << 8) | (data[i + 2] << 16);
    h = Math.imul(h, 0x01000193);
  }
  return h >>> 0;
}

async function draw() {
  if (drawing) { drawQueued = false; queueDraw(); return; }
  const f = latest;
  if (!f || f.seq === drawnSeq) return;
  drawing = true;
  try {
    drawnSeq = f.seq;
    if (lib) {
      lib.ed_fap_clear();
      for (let n = 3; n <= NUM_FAPS; n++) if (present(f, n)) lib.ed_fap_set(n, f.v[n - 1]);
      const len = lib.ed_render_svg();
      if (len > 0) {
        const svg = new TextDecoder().decode(new Uint8Array(lib.memory.buffer, lib.ed_out_buf(), len));
        img.src = 'data:image/svg+xml;charset=utf-8,' + encodeURIComponent(svg);
        await img.decode();
        const canvas = $('face2d'), ctx = canvas.getContext('2d');
        ctx.fillStyle = '#fff';
        ctx.fillRect(0, 0, canvas.width, canvas.height);
        ctx.drawImage(img, 0, 0, canvas.width, canvas.height);
      }
    }
    if (face3d) {
      const mask = new Uint8Array(9), values = new Int32Array(NUM_FAPS);
      for (let n = 3; n <= NUM_FAPS; n++)
        if (present(f, n)) { mask[(n - 1) >> 3] |= 1 << ((n - 1) & 7); values[n - 1] = f.v[n - 1]; }
      face3d.setFrame(values, mask); /* draws at the next animation frame */
      if (view.probe) face3d.draw(); /* now: the probe reads its pixels below */
    }
    showTable(f);
    $('frame-caption').textContent = 'frame ' + f.n + ' (t = ' + (f.t / 1000).toFixed(2) + ' s, ' + (f.intra ? 'intra' : 'inter') + ')';
    view.shown = f;
    view.draws++;
    const now = performance.now();
    drawTimes.push(now);
    while (drawTimes.length && now - drawTimes[0] > 1000) drawTimes.shift();
    $('s-page-fps').textContent = drawTimes.length;
    if (view.probe)
      view.probes.push({seq: f.seq, h2: hashCanvas($('face2d')), h3: face3d ? hashCanvas($('face3d')) : 0});
  } catch (e) {
    $('face3d-note').textContent = 'drawing failed: ' + e.message;
  } finally {
    drawing = false;
    if (latest && latest.seq !== drawnSeq) queueDraw();
  }
}

function connect() {
  const es = new EventSource('events');
  const conn = $('conn');
  es.addEventListener('frame', (e) => onEvent(JSON.parse(e.data)));
  es.addEventListener('status', (e) => onEvent(JSON.parse(e.data)));
  es.onopen = () => { view.connected = true; conn.textContent = 'connected'; conn.className = 'pill ok'; };
  /* EventSource reconnects by itself (the server asks for 1 s); the server then sends the
   * current frame first. */
  es.onerror = () => {
    view.connected = false;
    conn.textContent = es.readyState === EventSource.CLOSED ? 'closed' : 'reconnecting\u2026';
    conn.className = 'pill bad';
  };
  view.source = es;
}
/* Tests: drop the connection and open a new one, as EventSource does after a network error. */
view.reconnect = () => { view.source.close(); connect(); };

function b64bytes(b64) { return Uint8Array.from(atob(b64), (c) => c.charCodeAt(0)); }

async function start() {
  if (PEPFAP_WASM_BASE64) {
    try {
      lib = (await WebAssembly.instantiate(b64bytes(PEPFAP_WASM_BASE64), {})).instance.exports;
    } catch (e) {
      lib = null;
    }
  }
  buildFapTable();
  const note = $('face3d-note');
  const no3d = /[?&]no3d(=|&|$)/.test(location.search); /* ?no3d: the 2-D face alone */
  if (typeof Face3D !== 'undefined' && FACE3D_WASM_BASE64 && !no3d) {
    try {
      face3d = await Face3D.create($('face3d'), b64bytes(FACE3D_WASM_BASE64));
      face3d.setView(25, 4, 1.0); /* a 3/4 view with the whole head in the canvas */
      note.textContent = '';
    } catch (e) {
      face3d = null;
      note.textContent = '3-D head unavailable here: ' + e.message;
    }
  } else
    note.textContent = no3d ? '3-D head off (?no3d)' : 'The 3-D head is not in this build yet (face3d/): the 2-D face shows the stream.';
  if (!lib) {
    const c = $('face2d').getContext('2d');
    c.font = '14px sans-serif';
    c.fillText('This build has no WebAssembly face (clang failed at build time).', 10, 30);
  }
  view.has3d = !!face3d;
  view.face3d = face3d;
  view.ready = true;
  connect();
}

start();
