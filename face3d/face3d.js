// SPDX-License-Identifier: Zlib
/*
 * face3d.js: the 3-D head (face3d/face3d.c compiled to build/face3d/face3d.wasm) drawn with
 * WebGL2 directly. A plain script, no modules, no library; it defines one global, Face3D:
 *
 *   Face3D.create(canvas, wasmBytes) -> Promise<face>   wasmBytes: ArrayBuffer / Uint8Array
 *   face.setFrame(values, mask)   values: Int32Array(68), values[n-1] = FAP n in FAP units;
 *                                 mask: Uint8Array(9), bit ((n-1)&7) of mask[(n-1)>>3] = FAP n
 *                                 present (unmasked = 0). Poses the head and schedules a draw.
 *   face.draw()                   draws now
 *   face.setView(yawDeg, pitchDeg, zoom)
 *                                 yaw > 0 turns the face's left side toward the viewer, pitch > 0
 *                                 looks from above, zoom 1 fits the head (default 32, 6, 1.2: a 3/4 view). Drag orbits, the wheel zooms.
 *   face.info                     {vertices, triangles}
 *
 * The deformation is the C code's (the same as `pepfap render --3d`): this file only moves the
 * posed vertices and normals to the GPU and lights them (per pixel; a key light from the upper
 * left and a fill from the right, the same constants as face3d/raster.c).
 */
(function (global) {
  'use strict';

  const VS = `#version 300 es
in vec3 aPos;
in vec3 aNrm;
in vec4 aCol;
uniform mat4 uMV;
uniform mat4 uP;
out vec3 vN;
out vec4 vC;
out vec3 vV;
void main() {
  vec4 p = uMV * vec4(aPos, 1.0);
  vN = mat3(uMV) * aNrm;
  vC = aCol;
  vV = p.xyz;
  gl_Position = uP * p;
}`;

  /* camera space: x right, y up, z toward the viewer (the C side's view space has y down) */
  const FS = `#version 300 es
precision highp float;
in vec3 vN;
in vec4 vC;
in vec3 vV;
out vec4 outColor;
const vec3 KEY = normalize(vec3(-0.45, 0.55, 0.70));
const vec3 FILL = normalize(vec3(0.65, -0.05, 0.55));
void main() {
  if (!gl_FrontFacing) { outColor = vec4(52.0, 16.0, 18.0, 255.0) / 255.0; return; }
  vec3 n = normalize(vN);
  vec3 v = normalize(-vV);
  vec3 h = normalize(KEY + v);
  float dk = clamp(dot(n, KEY), 0.0, 1.0);
  float df = clamp(dot(n, FILL), 0.0, 1.0);
  float sp = pow(clamp(dot(n, h), 0.0, 1.0), 32.0) * 0.35 * vC.a;
  vec3 c = vC.rgb * (0.34 + 0.72 * dk + 0.34 * df) + vec3(sp);
  outColor = vec4(min(c, vec3(1.0)), 1.0);
}`;

  const VIEW_DIST = 700, CX = 100, CY = 112, CZ = 0, VIEW_H = 235;

  function compile(gl, type, src) {
    const s = gl.createShader(type);
    gl.shaderSource(s, src);
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error('face3d: shader: ' + gl.getShaderInfoLog(s));
    return s;
  }

  /* column-major 4x4 helpers */
  function mul(a, b) {
    const o = new Float32Array(16);
    for (let c = 0; c < 4; c++)
      for (let r = 0; r < 4; r++) {
        let s = 0;
        for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k];
        o[c * 4 + r] = s;
      }
    return o;
  }
  function ident() { const m = new Float32Array(16); m[0] = m[5] = m[10] = m[15] = 1; return m; }

  function create(canvas, wasmBytes) {
    const gl = canvas.getContext('webgl2', {antialias: true, preserveDrawingBuffer: true});
    if (!gl) return Promise.reject(new Error('face3d: WebGL2 is not available in this browser'));
    return WebAssembly.instantiate(wasmBytes, {}).then((result) => {
      const lib = result.instance.exports;
      if (lib.f3_init() !== 0) throw new Error('face3d: the head does not fit its arrays');
      const nv = lib.f3_nverts(), nt = lib.f3_ntris();
      const mem = () => lib.memory.buffer;

      const prog = gl.createProgram();
      gl.attachShader(prog, compile(gl, gl.VERTEX_SHADER, VS));
      gl.attachShader(prog, compile(gl, gl.FRAGMENT_SHADER, FS));
      gl.bindAttribLocation(prog, 0, 'aPos');
      gl.bindAttribLocation(prog, 1, 'aNrm');
      gl.bindAttribLocation(prog, 2, 'aCol');
      gl.linkProgram(prog);
      if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) throw new Error('face3d: ' + gl.getProgramInfoLog(prog));
      const uMV = gl.getUniformLocation(prog, 'uMV'), uP = gl.getUniformLocation(prog, 'uP');

      const vao = gl.createVertexArray();
      gl.bindVertexArray(vao);
      const posBuf = gl.createBuffer(), nrmBuf = gl.createBuffer(), colBuf = gl.createBuffer(), idxBuf = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, posBuf);
      gl.bufferData(gl.ARRAY_BUFFER, nv * 12, gl.DYNAMIC_DRAW);
      gl.enableVertexAttribArray(0);
      gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 0, 0);
      gl.bindBuffer(gl.ARRAY_BUFFER, nrmBuf);
      gl.bufferData(gl.ARRAY_BUFFER, nv * 12, gl.DYNAMIC_DRAW);
      gl.enableVertexAttribArray(1);
      gl.vertexAttribPointer(1, 3, gl.FLOAT, false, 0, 0);
      gl.bindBuffer(gl.ARRAY_BUFFER, colBuf);
      gl.bufferData(gl.ARRAY_BUFFER, new Uint8Array(mem(), lib.f3_col(), nv * 4), gl.STATIC_DRAW);
      gl.enableVertexAttribArray(2);
      gl.vertexAttribPointer(2, 4, gl.UNSIGNED_BYTE, true, 0, 0);
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, idxBuf);
      gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, new Uint32Array(mem(), lib.f3_tri(), nt * 3), gl.STATIC_DRAW);
      gl.bindVertexArray(null);

      let yaw = 32, pitch = 6, zoom = 1.2, pending = 0;

      function upload() {
        gl.bindBuffer(gl.ARRAY_BUFFER, posBuf);
        gl.bufferSubData(gl.ARRAY_BUFFER, 0, new Float32Array(mem(), lib.f3_pos(), nv * 3));
        gl.bindBuffer(gl.ARRAY_BUFFER, nrmBuf);
        gl.bufferSubData(gl.ARRAY_BUFFER, 0, new Float32Array(mem(), lib.f3_nrm(), nv * 3));
      }

      function matrices() {
        const r = Math.PI / 180, cy = Math.cos(yaw * r), sy = Math.sin(yaw * r);
        const cp = Math.cos(pitch * r), sp = Math.sin(pitch * r);
        /* the C view: x1 = x cy - z sy, z1 = x sy + z cy; y2 = y cp + z1 sp, z2 = -y sp + z1 cp;
         * then camera space: (x1, -y2, z2 - D) */
        const T = ident();
        T[12] = -CX; T[13] = -CY; T[14] = -CZ;
        const Y = ident();
        Y[0] = cy; Y[8] = -sy; Y[2] = sy; Y[10] = cy;
        const X = ident();
        X[5] = cp; X[9] = sp; X[6] = -sp; X[10] = cp;
        const F = ident();
        F[5] = -1; F[14] = -VIEW_DIST;
        const mv = mul(F, mul(X, mul(Y, T)));
        const w = canvas.width, h = canvas.height;
        const focal = 0.9 * h / VIEW_H * VIEW_DIST * Math.max(zoom, 0.05);
        const near = VIEW_DIST - 400, far = VIEW_DIST + 400;
        const P = new Float32Array(16);
        P[0] = 2 * focal / w;
        P[5] = 2 * focal / h;
        P[10] = -(far + near) / (far - near);
        P[11] = -1;
        P[14] = -2 * far * near / (far - near);
        return [mv, P];
      }

      const raf = global.requestAnimationFrame ? global.requestAnimationFrame.bind(global) : ((f) => setTimeout(f, 16));
      const cancel = global.cancelAnimationFrame ? global.cancelAnimationFrame.bind(global) : clearTimeout;

      function draw() {
        if (pending) cancel(pending); /* drawn now: the scheduled frame is not needed */
        pending = 0;
        if (gl.isContextLost()) return;
        const [mv, P] = matrices();
        gl.viewport(0, 0, canvas.width, canvas.height);
        gl.clearColor(246 / 255, 246 / 255, 248 / 255, 1);
        gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
        gl.enable(gl.DEPTH_TEST);
        gl.disable(gl.CULL_FACE);
        /* the C side's triangles are counter-clockwise in its y-down frame: clockwise on screen */
        gl.frontFace(gl.CW);
        gl.useProgram(prog);
        gl.uniformMatrix4fv(uMV, false, mv);
        gl.uniformMatrix4fv(uP, false, P);
        gl.bindVertexArray(vao);
        gl.drawElements(gl.TRIANGLES, nt * 3, gl.UNSIGNED_INT, 0);
        gl.bindVertexArray(null);
      }

      function schedule() {
        if (pending) return;
        pending = raf(draw);
      }

      const face = {
        info: {vertices: nv, triangles: nt},
        setFrame(values, mask) {
          const v = new Int32Array(mem(), lib.f3_values(), 68);
          const m = new Uint8Array(mem(), lib.f3_mask(), 9);
          v.fill(0);
          m.fill(0);
          if (values) v.set(values.subarray ? values.subarray(0, 68) : values.slice(0, 68));
          if (mask) m.set(mask.subarray ? mask.subarray(0, 9) : mask.slice(0, 9));
          lib.f3_update();
          upload();
          schedule();
        },
        draw,
        setView(yawDeg, pitchDeg, z) {
          if (Number.isFinite(yawDeg)) yaw = yawDeg;
          if (Number.isFinite(pitchDeg)) pitch = Math.max(-89, Math.min(89, pitchDeg));
          if (Number.isFinite(z) && z > 0) zoom = Math.max(0.2, Math.min(8, z));
          schedule();
        },
        getView() { return {yaw, pitch, zoom}; },
      };

      /* orbit by dragging, zoom with the wheel */
      let drag = null;
      canvas.style.touchAction = 'none';
      canvas.addEventListener('pointerdown', (e) => {
        drag = {x: e.clientX, y: e.clientY, yaw, pitch};
        if (canvas.setPointerCapture) canvas.setPointerCapture(e.pointerId);
      });
      canvas.addEventListener('pointermove', (e) => {
        if (!drag) return;
        face.setView(drag.yaw + (e.clientX - drag.x) * 0.5, drag.pitch + (e.clientY - drag.y) * 0.5, zoom);
      });
      const end = () => { drag = null; };
      canvas.addEventListener('pointerup', end);
      canvas.addEventListener('pointercancel', end);
      canvas.addEventListener('wheel', (e) => {
        e.preventDefault();
        face.setView(yaw, pitch, zoom * Math.exp(-e.deltaY * 0.0015));
      }, {passive: false});

      face.setFrame(null, null);
      draw();
      return face;
    });
  }

  global.Face3D = {create};
})(typeof window !== 'undefined' ? window : this);
