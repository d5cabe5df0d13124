// SPDX-License-Identifier: Zlib
// make bench-face3d: f3_update() (face3d_deform + normals) in build/face3d/face3d.wasm under node,
// frames alternating between neutral and open_jaw/smile/brows. Best of 5 runs of 200 frames.
'use strict';
const fs = require('fs');
WebAssembly.instantiate(fs.readFileSync(process.argv[2]), {}).then(({instance}) => {
  const L = instance.exports;
  let t = process.hrtime.bigint();
  L.f3_init();
  const build = Number(process.hrtime.bigint() - t) / 1e6;
  const v = new Int32Array(L.memory.buffer, L.f3_values(), 68), m = new Uint8Array(L.memory.buffer, L.f3_mask(), 9);
  let best = 1e9;
  for (let run = 0; run < 5; run++) {
    t = process.hrtime.bigint();
    for (let k = 0; k < 200; k++) {
      v.fill(0); m.fill(0);
      if (k & 1) { for (const [n, x] of [[3, 400], [12, 300], [13, 300], [31, 200], [32, 200], [19, 300]]) { v[n - 1] = x; m[(n - 1) >> 3] |= 1 << ((n - 1) & 7); } }
      L.f3_update();
    }
    best = Math.min(best, Number(process.hrtime.bigint() - t) / 1e6 / 200);
  }
  console.log(`face3d (wasm, node ${process.version}): build ${build.toFixed(2)} ms, f3_update ${best.toFixed(3)} ms/frame`);
});
