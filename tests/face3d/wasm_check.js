// SPDX-License-Identifier: Zlib
// make test-face3d: build/face3d/face3d.wasm run under node, checked against the FAP table
// (expected displacements = value x FAPU, FAPU from face.c's neutral points, by hand:
// MNS0 = 9.15.y - 2.2.y = 20, IRISD0 = 10). Usage: node wasm_check.js face3d.wasm
'use strict';
const fs = require('fs');
const bytes = fs.readFileSync(process.argv[2]);
let failed = 0;
function check(ok, what) { console.log((ok ? 'ok   ' : 'FAIL ') + what); if (!ok) failed++; }
WebAssembly.instantiate(bytes, {}).then(({instance}) => {
  const L = instance.exports;
  check(L.f3_init() === 0, 'f3_init builds the head');
  const nv = L.f3_nverts(), nt = L.f3_ntris();
  check(nv > 5000 && nt > 10000, `a real mesh: ${nv} vertices, ${nt} triangles`);
  const pos = () => new Float32Array(L.memory.buffer, L.f3_pos(), nv * 3);
  const FP = {'2.1': 0, '2.2': 1, '2.3': 2, '3.1': 14, '3.3': 16};  // face.h ids
  const at = (fdp) => { const i = L.f3_fp(FP[fdp]); const p = pos(); return [p[3 * i], p[3 * i + 1], p[3 * i + 2]]; };
  function frame(pairs) {
    const v = new Int32Array(L.memory.buffer, L.f3_values(), 68), m = new Uint8Array(L.memory.buffer, L.f3_mask(), 9);
    v.fill(0); m.fill(0);
    for (const [n, x] of pairs) { v[n - 1] = x; m[(n - 1) >> 3] |= 1 << ((n - 1) & 7); }
    L.f3_update();
  }
  frame([]);
  const neutral = Float32Array.from(pos());
  check(at('2.2')[1] === 158 && at('2.3')[1] === 158 && L.f3_fp(FP['2.2']) !== L.f3_fp(FP['2.3']),
        'neutral: the lips meet at y = 158 (2.2 and 2.3 are two vertices at one place)');
  check(Math.abs(at('3.3')[1] - at('3.1')[1] - 10) < 1e-5, 'neutral: the lids are IRISD0 = 10 apart');
  frame([[3, 500]]);
  const chin = at('2.1')[1] - neutral[3 * L.f3_fp(FP['2.1']) + 1];
  check(Math.abs(chin - 500 * 20 / 1024) < 1e-3, `open_jaw 500: the chin goes down ${chin.toFixed(4)} = 500 x MNS (9.7656)`);
  frame([[5, 300]]);
  const up = neutral[3 * L.f3_fp(FP['2.3']) + 1] - at('2.3')[1];
  check(Math.abs(up - 300 * 20 / 1024) < 1e-3, `raise_b_midlip 300: 2.3 goes up ${up.toFixed(4)} = 300 x MNS`);
  check(at('2.2')[1] === 158, 'raise_b_midlip does not move the upper lip');
  frame([[19, 1024]]);
  check(Math.abs(at('3.1')[1] - 102.5) < 1e-3, 'close_t_l_eyelid 1024: the upper lid reaches the lower lid');
  frame([]);
  let same = true;
  const p = pos();
  for (let i = 0; i < nv * 3; i++) if (p[i] !== neutral[i]) { same = false; break; }
  check(same, 'back to neutral: the undeformed mesh again');
  process.exit(failed ? 1 : 0);
}).catch((e) => { console.log('FAIL ' + e.message); process.exit(1); });
