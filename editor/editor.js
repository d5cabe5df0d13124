// SPDX-License-Identifier: Zlib
/*
 * The editor page's logic. It holds no model of its own: PEP values live in the wasm module as
 * Q14 (editor/wasm_glue.c), every conversion (decimal text -> Q14, Q14 -> decimal text), the
 * coupling, the FAPs, the face SVG and the export texts are computed there by the library. This
 * file only moves values between the controls and the module.
 */
'use strict';

const SYMMETRY = 1, COUPLING = 2;           /* PEPFAP_SYMMETRY, PEPFAP_COUPLING */
const Q14_ONE = 16384;
const REGIONS = [['brows', 0, 3], ['eyes', 3, 6], ['lips', 6, 10], ['jaw', 10, 12]];

let lib = null;            /* wasm exports */
let pepRows = [];          /* per PEP: {label, sides: [{slider, box}], coupled: [cell]} */
let fapRows = new Map();   /* FAP number -> {tr, value} */
let previousFaps = null;   /* FAP values of the previous state, for the "changed" highlight */
let imported = null;       /* {name, fps, frames: [Map n -> value]} while viewing a .fap file */
let playTimer = null;
let lastSvg = '';          /* the face as the library wrote it (innerHTML re-serialises it) */
let face3d = null;         /* the 3-D head (face3d.js), once it has started */
/* Where the sliders' values came from: the preset controls ({kind: 1 expr / 2 blend, a, b, w, k})
 * until a PEP is edited ({kind: 0}). The script line then names the preset instead of 12 numbers. */
let origin = {kind: 0};

const $ = (id) => document.getElementById(id);

/* ---- talking to the module ---------------------------------------------------------------- */
function cstr(ptr) {
  if (!ptr) return '';
  const mem = new Uint8Array(lib.memory.buffer);
  let end = ptr;
  while (mem[end]) end++;
  return new TextDecoder().decode(mem.subarray(ptr, end));
}

function outText(len) {
  if (len < 0) throw new Error('pepfap: ' + cstr(lib.ed_strerror(len)));
  return new TextDecoder().decode(new Uint8Array(lib.memory.buffer, lib.ed_out_buf(), len));
}

function putIn(text) {
  const bytes = new TextEncoder().encode(text);
  if (bytes.length > lib.ed_in_size()) throw new Error('text too long');
  new Uint8Array(lib.memory.buffer, lib.ed_in_buf(), bytes.length).set(bytes);
  return bytes.length;
}

/* Decimal text -> Q14, by the library's rule (the same as `pepfap fap --pep ID=VALUE`).
 * Returns {q, clamped} or null for text that is not a number. */
function parseQ14(text) {
  const err = lib.ed_parse_q14(putIn(text));
  if (err < 0) return null;
  return {q: lib.ed_parsed_q14(), clamped: err === 1};
}

/* Q14 -> the shortest decimal that parses back to the same Q14. */
function formatQ14(q) { return outText(lib.ed_format_q14(q)); }

/* A slider position (hundredths, an integer) as exact decimal text: -37 -> "-0.37". */
function hundredths(v) {
  const m = Math.abs(v);
  const frac = String(m % 100).padStart(2, '0').replace(/0+$/, '');
  return (v < 0 ? '-' : '') + Math.floor(m / 100) + (frac ? '.' + frac : '');
}

function options() {
  return ($('opt-symmetry').checked ? SYMMETRY : 0) | ($('opt-coupling').checked ? COUPLING : 0);
}

/* ---- building the controls ---------------------------------------------------------------- */
function buildPepTable() {
  const body = $('pep-table').tBodies[0];
  const nSided = lib.ed_num_sided_peps();
  for (const [region, from, to] of REGIONS) {
    const head = body.insertRow();
    head.className = 'region';
    const c = head.insertCell();
    c.colSpan = 6;
    c.textContent = region;
    for (let id = from; id < to; id++) {
      const label = cstr(lib.ed_pep_label(id));
      const row = {label, sides: [], coupled: []};
      const sides = id < nSided ? ['L', 'R'] : [''];
      sides.forEach((side, s) => {
        const tr = body.insertRow();
        tr.className = 'pep' + (s ? ' right' : '');
        if (s === 0) {
          const lc = tr.insertCell();
          lc.textContent = label;
          lc.rowSpan = sides.length;
          lc.className = 'pep-label';
          const mc = tr.insertCell();
          mc.textContent = cstr(lib.ed_pep_meaning(id));
          mc.rowSpan = sides.length;
          mc.className = 'meaning';
        }
        tr.insertCell().textContent = side === 'L' ? 'left' : side === 'R' ? 'right' : '';
        const slider = document.createElement('input');
        Object.assign(slider, {type: 'range', min: -100, max: 100, step: 1, value: 0});
        slider.id = 'pep-' + label + side;
        slider.title = 'PEP ' + label + (side ? ' ' + side : '');
        tr.insertCell().appendChild(slider);
        const box = document.createElement('input');
        Object.assign(box, {type: 'text', size: 7, value: '0'});
        box.id = 'pep-' + label + side + '-value';
        box.className = 'pep-value';
        tr.insertCell().appendChild(box);
        const cc = tr.insertCell();
        cc.className = 'coupled num';
        cc.id = 'pep-' + label + side + '-coupled';
        slider.addEventListener('input', () => setPepText(id, s, hundredths(Number(slider.value))));
        box.addEventListener('change', () => setPepText(id, s, box.value));
        row.sides.push({slider, box});
        row.coupled.push(cc);
      });
      pepRows.push(row);
    }
  }
}

function buildFapTable() {
  const body = $('fap-table').tBodies[0];
  for (let n = 3; n <= lib.ed_num_faps(); n++) {
    const tr = body.insertRow();
    tr.id = 'fap-' + n;
    tr.insertCell().textContent = 'F' + n;
    tr.insertCell().textContent = cstr(lib.ed_fap_name(n));
    const v = tr.insertCell();
    v.className = 'num';
    v.id = 'fap-' + n + '-value';
    tr.insertCell().textContent = cstr(lib.ed_fap_unit(n));
    tr.insertCell().textContent = cstr(lib.ed_fap_direction(n));
    fapRows.set(n, {tr, value: v});
  }
}

function buildPresets() {
  const rowSel = $('export-row-id');
  const n = lib.ed_num_expressions();
  /* A new preset takes the next free id; only user presets (after the paper's rows, which the
   * table generator keeps fixed) can be replaced. */
  rowSel.add(new Option('new preset, id ' + n, n));
  for (let id = lib.ed_num_paper_expressions(); id < n; id++)
    rowSel.add(new Option('replace id ' + id + ' (' + cstr(lib.ed_expression_name(id)) + ')', id));
  for (const sel of [$('preset-a'), $('preset-b')]) {
    for (let id = 0; id < lib.ed_num_expressions(); id++) {
      const o = document.createElement('option');
      o.value = id;
      o.textContent = cstr(lib.ed_expression_name(id));
      sel.appendChild(o);
    }
  }
}

/* ---- state changes ------------------------------------------------------------------------ */
function setPepText(id, side, text) {
  const p = parseQ14(text);
  const row = pepRows[id];
  if (!p) {
    row.sides[side].box.classList.add('bad');
    setStatus('PEP ' + row.label + ': "' + text + '" is not a number', true);
    return;
  }
  row.sides[side].box.classList.remove('bad');
  origin = {kind: 0};
  if (p.clamped) setStatus('PEP ' + row.label + ': ' + text + ' clamped to ' + formatQ14(p.q), true);
  lib.ed_pep_set(id, side, p.q);
  update();
}

function loadPreset() {
  const w = parseQ14(hundredths(Number($('preset-weight').value))).q;
  const k = parseQ14(hundredths(Number($('preset-intensity').value))).q;
  $('preset-weight-out').textContent = formatQ14(w);
  $('preset-intensity-out').textContent = formatQ14(k);
  const a = Number($('preset-a').value), b = Number($('preset-b').value);
  const err = lib.ed_load_blend(a, b, w, k);
  if (err < 0) { setStatus('blend: ' + cstr(lib.ed_strerror(err)), true); return; }
  origin = w === 0 ? {kind: 1, a, b: a, w: 0, k} : {kind: 2, a, b, w, k};
  update();
}

/* Recomputes everything from the PEPs in the module and refreshes the page. */
function update() {
  closeImport();
  const opts = options();
  const err = lib.ed_update(opts);
  if (err < 0) { setStatus('pep_to_fap: ' + cstr(lib.ed_strerror(err)), true); return; }
  const sym = (opts & SYMMETRY) !== 0;
  pepRows.forEach((row, id) => {
    row.sides.forEach(({slider, box}, s) => {
      const q = lib.ed_pep_get(id, s);
      const lockedRight = s === 1 && sym;
      const shown = lockedRight ? lib.ed_pep_get(id, 0) : q;
      slider.disabled = box.disabled = lockedRight;
      if (document.activeElement !== slider) slider.value = Math.round(shown * 100 / Q14_ONE);
      if (document.activeElement !== box || lockedRight) box.value = formatQ14(shown);
      const c = lib.ed_coupled_get(id, s);
      row.coupled[s].textContent = formatQ14(c);
      row.coupled[s].classList.toggle('differs', c !== shown);
    });
  });
  showFaps(err === 1 ? 'an input was clamped' : '');
  refreshExports();
  document.body.dataset.updates = String(Number(document.body.dataset.updates || 0) + 1);
}

/* Face and FAP table from the module's current FAP frame. */
function showFaps(note) {
  const now = new Map();
  for (const [n, r] of fapRows) {
    const masked = lib.ed_fap_masked(n) === 1;
    const v = lib.ed_fap_value(n);
    now.set(n, masked ? v : null);
    r.tr.hidden = !masked;
    r.value.textContent = masked ? String(v) : '';
    r.tr.classList.toggle('moved', masked && v !== 0);
    r.tr.classList.toggle('changed', previousFaps !== null && previousFaps.get(n) !== now.get(n));
  }
  previousFaps = now;
  lastSvg = outText(lib.ed_render_svg());
  $('face').innerHTML = lastSvg;
  show3d();
  setStatus(note || 'ready', Boolean(note));
}

/* The 3-D head shows the module's current FAP frame (every FAP, as the 2-D face does). */
function show3d() {
  if (!face3d) return;
  const values = new Int32Array(68), mask = new Uint8Array(9);
  for (let n = 1; n <= 68; n++) {
    if (lib.ed_fap_masked(n) !== 1) continue;
    values[n - 1] = lib.ed_fap_value(n);
    mask[(n - 1) >> 3] |= 1 << ((n - 1) & 7);
  }
  face3d.setFrame(values, mask);
}

function start3d() {
  const canvas = $('face3d');
  const fail = (why) => {
    window.pepfapEditor3dError = why;
    $('face3d-note').textContent = '3-D head not shown: ' + why;
    canvas.hidden = true;
  };
  if (typeof Face3D === 'undefined' || !FACE3D_WASM_BASE64) { fail('this build has no face3d module'); return; }
  const bytes = Uint8Array.from(atob(FACE3D_WASM_BASE64), (c) => c.charCodeAt(0));
  const dpr = Math.min(2, window.devicePixelRatio || 1); /* sharp on high-density screens */
  canvas.width = Math.round(360 * dpr);
  canvas.height = Math.round(400 * dpr);
  Face3D.create(canvas, bytes).then((f) => {
    face3d = f;
    canvas.addEventListener('dblclick', () => f.setView(32, 6, 1.2));
    show3d();
    f.draw();
    window.pepfapEditor3dReady = true;
  }).catch((e) => fail(e.message));
}

/* Preset names: what the script parser and the table generator accept (15 characters keeps it
 * within the script parser's name buffer). */
function exportName() {
  const raw = $('export-name').value.trim().toLowerCase().replace(/[^a-z0-9_]+/g, '_').slice(0, 15);
  return /^[a-z]/.test(raw) ? raw : 'my_expression';
}

/* Seconds (text) -> milliseconds, 0 .. 600 s; the default when the text is not a number. */
function milliseconds(id, fallback) {
  const v = Number($(id).value);
  return Number.isFinite(v) && v >= 0 && v <= 600 ? Math.round(v * 1000) : fallback;
}

const NOTE_SIDES_DIFFER = 1, NOTE_APPROX = 2, NOTE_TOO_LONG = 4;

function refreshExports() {
  const name = exportName();
  const fap = outText(lib.ed_fap_text(putIn('pepfap')));
  $('export-fap').value = fap;
  $('export-fap-cmd').textContent = pepCommand();
  const a = $('export-fap-download');
  if (a.href.startsWith('blob:')) URL.revokeObjectURL(a.href);
  a.href = URL.createObjectURL(new Blob([fap], {type: 'text/plain'}));
  a.download = name + '.fap';

  const o = origin;
  $('export-script').value = outText(lib.ed_script_line(options(), o.kind, o.a || 0, o.b || 0, o.w || 0,
    o.k || 0, milliseconds('export-in', 500), milliseconds('export-hold', 1000)));
  let notes = lib.ed_export_notes();
  const sn = [];
  if (notes & NOTE_APPROX) sn.push('a value is rounded by 1/16384: the script reads 4 decimals');
  if (notes & NOTE_TOO_LONG) sn.push('longer than the 120 characters a script line may have: use fewer PEPs');
  if (!(options() & COUPLING)) sn.push('the demo always plays with coupling on');
  $('export-script-note').textContent = sn.join('; ');

  /* A replacement keeps the replaced preset's name, so scripts and --preset that use it still work. */
  const rowId = Number($('export-row-id').value);
  const replacing = rowId < lib.ed_num_expressions();
  const rowName = replacing ? cstr(lib.ed_expression_name(rowId)) : name;
  $('export-row').value = outText(lib.ed_table_row(rowId, putIn(rowName), options()));
  notes = lib.ed_export_notes();
  const rn = [];
  if (replacing) rn.push('put it in place of row ' + rowId + ' (' + rowName + '), which keeps its name');
  if (notes & NOTE_SIDES_DIFFER) rn.push('a table row holds one value per PEP for both sides: the left side was written');
  $('export-row-note').textContent = rn.join('; ');
}

/* The `pepfap fap` command line that prints the same frame. */
function pepCommand() {
  const opts = options();
  const args = ['pepfap fap'];
  if (!(opts & SYMMETRY)) args.push('--no-symmetry');
  if (!(opts & COUPLING)) args.push('--no-coupling');
  pepRows.forEach((row, id) => {
    const sided = row.sides.length === 2;
    if (sided && !(opts & SYMMETRY)) {
      ['L', 'R'].forEach((side, s) => {
        const q = lib.ed_pep_get(id, s);
        if (q) args.push('--pep ' + row.label + side + '=' + formatQ14(q));
      });
    } else {
      const q = lib.ed_pep_get(id, 0);
      if (q) args.push('--pep ' + row.label + '=' + formatQ14(q));
    }
  });
  return args.join(' ');
}

function setStatus(text, warn) {
  const s = $('status');
  s.textContent = text;
  s.classList.toggle('warn', Boolean(warn));
}

/* ---- import ------------------------------------------------------------------------------- */
/* A lenient .fap reader (A.5 of the .fap notes): LF/CRLF/CR, blank and '#' lines anywhere, the
 * name may hold spaces, 68 or 69 mask tokens, FAP 1 (4 tokens) / FAP 2 (6 tokens) skipped, float
 * values rounded to nearest (ties away from zero). Values are clamped by the library on display. */
function parseFap(text) {
  const lines = text.split(/\r\n|\r|\n/).map((l) => l.trim()).filter((l) => l && !l.startsWith('#'));
  if (!lines.length) throw new Error('empty file');
  const head = lines[0].split(/\s+/);
  if (head.length < 4) throw new Error('header needs 4 fields');
  const fps = Number(head[head.length - 2]);
  const frames = [];
  for (let i = 1; i + 1 < lines.length; i += 2) {
    const mask = lines[i].split(/\s+/);
    if (mask.length !== 68 && mask.length !== 69) throw new Error('line ' + (i + 1) + ': mask has ' + mask.length + ' tokens');
    const vals = lines[i + 1].split(/\s+/).map(Number);
    const number = vals[0];
    /* FAP 1/2 take 4 and 6 values (Xface, the reference encoder) or one each (Greta): the count
     * of values on the line says which. */
    const flagged = (n) => mask[n - 1] !== '0';
    let low = 0;
    for (let n = 3; n <= 68; n++) if (flagged(n)) low++;
    const standard = low + (flagged(1) ? 4 : 0) + (flagged(2) ? 6 : 0);
    const single = low + (flagged(1) ? 1 : 0) + (flagged(2) ? 1 : 0);
    if (vals.length - 1 !== standard && vals.length - 1 !== single)
      throw new Error('line ' + (i + 2) + ': ' + (vals.length - 1) + ' values for ' + low + ' flagged FAPs');
    const greta = vals.length - 1 !== standard;
    let k = 1;
    const frame = new Map();
    for (let n = 1; n <= 68; n++) {
      if (!flagged(n)) continue;
      if (n === 1) { k += greta ? 1 : 4; continue; }
      if (n === 2) { k += greta ? 1 : 6; continue; }
      const v = vals[k++];
      if (!Number.isFinite(v)) throw new Error('frame ' + number + ': bad value for F' + n);
      frame.set(n, Math.sign(v) * Math.round(Math.abs(v)));
    }
    if (!Number.isInteger(number) || number < 0) throw new Error('line ' + (i + 2) + ': bad frame number');
    frames[number] = frame;
  }
  for (let f = 0; f < frames.length; f++) if (!frames[f]) frames[f] = new Map(); /* gaps: all zero */
  if (!frames.length) throw new Error('no frames');
  return {name: head.slice(1, -2).join(' '), fps: fps > 0 ? fps : 25, frames};
}

function showImportedFrame(k) {
  const f = imported.frames[k];
  lib.ed_fap_clear();
  let clamped = 0;
  for (const [n, v] of f) if (lib.ed_fap_set(n, v) === 1) clamped++;
  $('import-frame').value = k;
  $('import-info').textContent = 'frame ' + k + ' of ' + imported.frames.length + ' (' + imported.name + ')';
  $('face-caption').textContent = 'imported frame ' + k;
  showFaps(clamped ? clamped + ' value(s) of this frame clamped to the FAP ranges' : '');
  $('export-fap').value = outText(lib.ed_fap_text(putIn('pepfap')));
  $('export-fap-cmd').textContent = 'the imported frame';
}

function openImport(file) {
  file.text().then((text) => {
    try {
      imported = parseFap(text);
    } catch (e) {
      setStatus(file.name + ': ' + e.message, true);
      return;
    }
    const r = $('import-frame');
    r.max = imported.frames.length - 1;
    r.disabled = false;
    document.body.classList.add('importing');
    showImportedFrame(0);
  });
}

function closeImport() {
  if (!imported) return;
  stopPlay();
  imported = null;
  document.body.classList.remove('importing');
  $('import-frame').disabled = true;
  $('import-info').textContent = '';
  $('face-caption').textContent = '';
  $('import-file').value = '';
}

function stopPlay() {
  if (playTimer) clearInterval(playTimer);
  playTimer = null;
  $('import-play').textContent = 'play';
}

function stepImport(d) {
  if (!imported) return;
  const n = imported.frames.length;
  showImportedFrame((Number($('import-frame').value) + d + n) % n);
}

/* ---- start -------------------------------------------------------------------------------- */
function wire() {
  $('opt-symmetry').addEventListener('change', () => {
    if (!$('opt-symmetry').checked) {
      /* Unlocking: the right side starts where the left side is, so the face does not jump. */
      for (let id = 0; id < lib.ed_num_sided_peps(); id++) lib.ed_pep_set(id, 1, lib.ed_pep_get(id, 0));
    }
    update();
  });
  $('opt-coupling').addEventListener('change', update);
  $('btn-neutral').addEventListener('click', () => { lib.ed_pep_reset(); origin = {kind: 0}; update(); });
  for (const id of ['preset-a', 'preset-b', 'preset-weight', 'preset-intensity'])
    $(id).addEventListener('input', loadPreset);
  $('btn-preset').addEventListener('click', loadPreset);
  for (const id of ['export-name', 'export-in', 'export-hold', 'export-row-id'])
    $(id).addEventListener('input', refreshExports);
  $('import-file').addEventListener('change', (e) => { if (e.target.files[0]) openImport(e.target.files[0]); });
  $('import-frame').addEventListener('input', () => { if (imported) { stopPlay(); showImportedFrame(Number($('import-frame').value)); } });
  $('import-prev').addEventListener('click', () => { stopPlay(); stepImport(-1); });
  $('import-next').addEventListener('click', () => { stopPlay(); stepImport(1); });
  $('import-play').addEventListener('click', () => {
    if (!imported) return;
    if (playTimer) { stopPlay(); return; }
    $('import-play').textContent = 'pause';
    playTimer = setInterval(() => stepImport(1), 1000 / imported.fps);
  });
  $('import-close').addEventListener('click', update);
}

async function start() {
  if (!PEPFAP_WASM_BASE64) {
    setStatus('This build of pepfap has no WebAssembly module (clang failed when it was built): nothing can be computed.', true);
    return;
  }
  const bytes = Uint8Array.from(atob(PEPFAP_WASM_BASE64), (c) => c.charCodeAt(0));
  const {instance} = await WebAssembly.instantiate(bytes, {});
  lib = instance.exports;
  buildPepTable();
  buildFapTable();
  buildPresets();
  wire();
  update();
  window.pepfapEditor = {svg: () => lastSvg, lib, face3d: () => face3d}; /* for tests */
  window.pepfapEditorReady = true;
  start3d();
}

start().catch((e) => setStatus('failed to start: ' + e.message, true));
