// The 3-D view: the cloth lit and turning in real time, in WebGL2. Its fragment shader is
// drawloom's own model (cloth.glsl: the distant and close-up models and their blend), reading
// the weave maps' pyramid, the class tables, the threads and the drawdown that the WASM build
// exports (WebCloth). `checkShader` evaluates a grid of directions in that shader, into a float
// target, for the browser test to hold against the crate.
//
// Light: a sun the user turns (radiance × cosine, no cast shadows), a uniform sky taken as one
// direction, the normal (its BSDF value × π × sky), and, in backlight mode, a bright panel
// behind the cloth that shines through the threads (the BSDF towards −n × π × panel) and
// straight through the gaps (pass-through × panel).

// A WebGL2 texture may be 4096 across on any device; the maps' atlas (28 floats a texel, both
// sides) is kept under 120 MB.
const MAX_TEXTURE = 4096;
const MAX_ATLAS_TEXELS = 1 << 19;
// The camera's vertical field of view, radians.
const FOV = 0.6;

const VERTEX = `#version 300 es
precision highp float;
in vec3 aPos; in vec3 aNormal; in vec3 aDpdv; in vec2 aUv;
uniform mat4 uViewProj;
uniform vec2 uMmPerUv;
out vec3 vPos; out vec3 vNormal; out vec3 vDpdv; out vec2 vXY;
void main() {
  vPos = aPos; vNormal = aNormal; vDpdv = aDpdv; vXY = aUv * uMmPerUv;
  gl_Position = uViewProj * vec4(aPos, 1.0);
}`;

const FRAGMENT_MAIN = `
in vec3 vPos; in vec3 vNormal; in vec3 vDpdv; in vec2 vXY;
uniform vec3 uEye;
uniform vec3 uSunDir;       // towards the sun
uniform vec3 uSun;          // its irradiance (radiance × solid angle)
uniform vec3 uSky;          // the sky's radiance
uniform vec3 uPanel;        // the backlight panel's radiance (0 when off)
uniform vec3 uBackground;   // what is seen through the gaps when the panel is off: the sky
uniform float uExposure;
uniform bool uSwapSides;    // show the back where the front would be
out vec4 outColor;

float filmic(float x) {
  const float s = 0.6;
  return x <= s ? x : s + (1.0 - s) * (1.0 - exp(-(x - s) / (1.0 - s)));
}
float toSrgb(float x) {
  x = clamp(x, 0.0, 1.0);
  return x <= 0.0031308 ? 12.92 * x : 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}

void main() {
  vec3 v = normalize(uEye - vPos);
  bool front = gl_FrontFacing != uSwapSides;
  int side = front ? 0 : 1;
  vec3 n = normalize(vNormal) * (gl_FrontFacing ? 1.0 : -1.0);
  vec3 tw = vDpdv - n * dot(n, vDpdv);
  tw = dot(tw, tw) > 1e-20 ? normalize(tw) : normalize(cross(n, abs(n.x) < 0.9 ? vec3(1, 0, 0) : vec3(0, 1, 0)));
  mat3 toLocal = transpose(mat3(tw, cross(tw, n), n));
  vec3 wo = toLocal * v;
  if (wo.z < 1e-3) wo = normalize(vec3(wo.xy, 1e-3));
  // The footprint: half a pixel each way, in fabric mm (as the path tracer's primary rays).
  vec2 fp = 0.5 * max(abs(dFdx(vXY)), abs(dFdy(vXY))) + 1e-6;
  ClothPoint c = clothPoint(side, vXY, vec2(fp.x, 0.0), vec2(0.0, fp.y));
  ClothOut o = clothOut(c, wo);
  vec3 sun = toLocal * uSunDir;
  vec3 L = clothEvalFrom(c, o, wo, sun) * abs(sun.z) * uSun;
  L += clothEvalFrom(c, o, wo, vec3(0.0, 0.0, 1.0)) * PI * uSky;
  float through = clothPassThrough(c, wo);
  if (uPanel != vec3(0.0)) {
    L += clothEvalFrom(c, o, wo, vec3(0.0, 0.0, -1.0)) * PI * uPanel + through * uPanel;
  } else {
    L += through * uBackground;
  }
  L *= uExposure;
  outColor = vec4(toSrgb(filmic(L.r)), toSrgb(filmic(L.g)), toSrgb(filmic(L.b)), 1.0);
}`;

const CHECK_VERTEX = `#version 300 es
in vec2 aPos;
void main() { gl_Position = vec4(aPos, 0.0, 1.0); }`;

const CHECK_MAIN = `
uniform sampler2D uPairs;   // two texels a pair: (wo, 0), (wi, 0)
uniform int uMode;          // 0 distant, 1 close-up, 2 blend
uniform int uCheckSide;
uniform vec2 uCheckXY;
uniform float uRadius;
uniform int uWidth;
out vec4 outColor;
void main() {
  int k = int(gl_FragCoord.y) * uWidth + int(gl_FragCoord.x);
  int w = textureSize(uPairs, 0).x;
  vec3 wo = texelFetch(uPairs, ivec2((2 * k) % w, (2 * k) / w), 0).xyz;
  vec3 wi = texelFetch(uPairs, ivec2((2 * k + 1) % w, (2 * k + 1) / w), 0).xyz;
  vec2 r = vec2(uRadius);
  ClothPoint c = clothPoint(uCheckSide, uCheckXY, vec2(r.x, 0.0), vec2(0.0, r.y));
  vec3 v;
  if (uMode == 0) v = distantEval(uCheckSide, lookupAniso(uCheckSide, uCheckXY, vec2(r.x, 0.0), vec2(0.0, r.y)), wo, wi);
  else if (uMode == 1) v = closeUpEval(uCheckSide, closeUpPoint(uCheckSide, uCheckXY), fibreCoverAt(uCheckSide, uCheckXY), wo, wi);
  else v = clothEval(c, wo, wi);
  outColor = vec4(v, 1.0);
}`;

// The page's tone curve and sRGB encoding, as the shader and `drawloom render` have them.
function filmic(x) {
  const s = 0.6;
  return x <= s ? x : s + (1 - s) * (1 - Math.exp(-(x - s) / (1 - s)));
}
function toSrgb(x) {
  x = Math.min(Math.max(x, 0), 1);
  return x <= 0.0031308 ? 12.92 * x : 1.055 * x ** (1 / 2.4) - 0.055;
}

function compile(gl, type, source) {
  const s = gl.createShader(type);
  gl.shaderSource(s, source);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) {
    throw new Error(`shader: ${gl.getShaderInfoLog(s)}`);
  }
  return s;
}

function program(gl, vertex, fragment) {
  const p = gl.createProgram();
  gl.attachShader(p, compile(gl, gl.VERTEX_SHADER, vertex));
  gl.attachShader(p, compile(gl, gl.FRAGMENT_SHADER, fragment));
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(`link: ${gl.getProgramInfoLog(p)}`);
  return p;
}

// A float texture array of `layers` RGBA layers from `data`, `channels` floats a texel
// interleaved (texel-major), split into quads.
function quadArray(gl, width, height, data, channels) {
  const quads = channels / 4;
  const layers = data.length / (width * height * channels);
  const t = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D_ARRAY, t);
  gl.texStorage3D(gl.TEXTURE_2D_ARRAY, 1, gl.RGBA32F, width, height, layers * quads);
  const plane = new Float32Array(width * height * 4);
  for (let l = 0; l < layers; l++) {
    for (let q = 0; q < quads; q++) {
      for (let i = 0; i < width * height; i++) {
        const src = (l * width * height + i) * channels + 4 * q;
        plane.set(data.subarray(src, src + 4), 4 * i);
      }
      gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, 0, 0, 0, l * quads + q, width, height, 1, gl.RGBA, gl.FLOAT, plane);
    }
  }
  nearest(gl, gl.TEXTURE_2D_ARRAY);
  return t;
}

function nearest(gl, target) {
  gl.texParameteri(target, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.texParameteri(target, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  gl.texParameteri(target, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
  gl.texParameteri(target, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
}

function texture2d(gl, format, internal, type, width, height, data) {
  const t = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, t);
  gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
  gl.texImage2D(gl.TEXTURE_2D, 0, internal, width, height, 0, format, type, data);
  nearest(gl, gl.TEXTURE_2D);
  return t;
}

// Everything one cloth's shaders read, on the GPU.
export class ClothTextures {
  constructor(gl, cloth, filtered) {
    this.gl = gl;
    const [dNodes, dirNodes, nCos, nSin] = cloth.table_sizes();
    this.sizes = [dNodes, dirNodes, nCos, nSin];
    this.classD = quadArray(gl, dNodes, dNodes, cloth.class_d(), 32);
    this.classDir = quadArray(gl, dirNodes, dirNodes, cloth.class_dir(), 16);
    this.flatWeftD = quadArray(gl, dNodes, dNodes, cloth.flat_weft_d(), 4);
    if (filtered) {
      for (const t of [this.classD, this.classDir, this.flatWeftD]) {
        gl.bindTexture(gl.TEXTURE_2D_ARRAY, t);
        gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_MIN_FILTER, gl.LINEAR);
        gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
      }
    }
    this.classConsts = cloth.class_consts();
    this.constants = cloth.constants();
    this.facetD = texture2d(gl, gl.RED, gl.R32F, gl.FLOAT, 1025, 2, cloth.facet_d());
    const albedo = cloth.facet_albedo();
    this.facetAlbedo = texture2d(gl, gl.RG, gl.RG32F, gl.FLOAT, nSin, 2 * nCos, albedo);
    // The pyramid in one atlas per side: level 0 at the left, the rest stacked beside it.
    const levels = cloth.levels();
    const sizes = [...Array(levels).keys()].map((l) => cloth.level_size(l));
    const [w0, h0] = sizes[0];
    const atlasW = w0 + (levels > 1 ? sizes[1][0] : 0);
    const atlasH = Math.max(h0, sizes.slice(1).reduce((s, [, h]) => s + h, 0));
    if (atlasW > MAX_TEXTURE || atlasH > MAX_TEXTURE || atlasW * atlasH > MAX_ATLAS_TEXELS || levels > 16) {
      throw new Error(`this draft's repeat (${w0} × ${h0} threads) is too large for the 3-D view`);
    }
    this.levelInfo = new Int32Array(64);
    const atlas = new Float32Array(2 * atlasW * atlasH * 28);
    let y = 0;
    for (let l = 0; l < levels; l++) {
      const [w, h] = sizes[l];
      const [ox, oy] = l === 0 ? [0, 0] : [w0, y];
      if (l > 0) y += h;
      this.levelInfo.set([ox, oy, w, h], 4 * l);
      for (let side = 0; side < 2; side++) {
        const texels = cloth.level_texels(l, side === 1);
        for (let r = 0; r < h; r++) {
          const dst = ((side * atlasH + oy + r) * atlasW + ox) * 28;
          atlas.set(texels.subarray(r * w * 28, (r + 1) * w * 28), dst);
        }
      }
    }
    this.maps = quadArray(gl, atlasW, atlasH, atlas, 28);
    const startsW = Math.max(w0, h0) + 1;
    const starts = new Float32Array(startsW * 2 * levels);
    for (let l = 0; l < levels; l++) {
      starts.set(cloth.level_col_start(l), 2 * l * startsW);
      starts.set(cloth.level_row_start(l), (2 * l + 1) * startsW);
    }
    this.starts = texture2d(gl, gl.RED, gl.R32F, gl.FLOAT, startsW, 2 * levels, starts);
    // The threads and the drawdown, for the point query.
    const ends = w0, picks = h0;
    const threadsW = Math.max(ends, picks);
    const threads = new Float32Array(threadsW * 4 * 4);
    for (const [row, list, count] of [[0, cloth.warp_threads(), ends], [2, cloth.weft_threads(), picks]]) {
      for (let k = 0; k < count; k++) {
        threads.set(list.subarray(8 * k, 8 * k + 4), (row * threadsW + k) * 4);
        threads.set(list.subarray(8 * k + 4, 8 * k + 8), ((row + 1) * threadsW + k) * 4);
      }
    }
    this.threads = texture2d(gl, gl.RGBA, gl.RGBA32F, gl.FLOAT, threadsW, 4, threads);
    this.up = texture2d(gl, gl.RED, gl.R8, gl.UNSIGNED_BYTE, ends, picks, cloth.drawdown_up());
    this.shape = cloth.shape();
    // The stray fibres' mask (the shader filters it as the crate does).
    const res = cloth.fibre_res();
    this.hasFibres = res > 0;
    const fres = Math.max(res, 1);
    this.fibres = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D_ARRAY, this.fibres);
    gl.texStorage3D(gl.TEXTURE_2D_ARRAY, 1, gl.R8, fres, fres, 2);
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
    for (let side = 0; side < 2; side++) {
      const cells = res > 0 ? cloth.fibre_cells(side === 1) : new Uint8Array(1);
      gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, 0, 0, 0, side, fres, fres, 1, gl.RED, gl.UNSIGNED_BYTE, cells);
    }
    nearest(gl, gl.TEXTURE_2D_ARRAY);
    this.repeatMm = [this.constants[24], this.constants[25]];
  }

  // Bind every texture and uniform of cloth.glsl to `prog`.
  bind(prog) {
    const gl = this.gl;
    const units = [
      ["uClassD", gl.TEXTURE_2D_ARRAY, this.classD],
      ["uClassDir", gl.TEXTURE_2D_ARRAY, this.classDir],
      ["uFlatWeftD", gl.TEXTURE_2D_ARRAY, this.flatWeftD],
      ["uFacetD", gl.TEXTURE_2D, this.facetD],
      ["uFacetAlbedo", gl.TEXTURE_2D, this.facetAlbedo],
      ["uMaps", gl.TEXTURE_2D_ARRAY, this.maps],
      ["uStarts", gl.TEXTURE_2D, this.starts],
      ["uThreads", gl.TEXTURE_2D, this.threads],
      ["uUp", gl.TEXTURE_2D, this.up],
      ["uFibres", gl.TEXTURE_2D_ARRAY, this.fibres],
    ];
    units.forEach(([name, target, tex], unit) => {
      gl.activeTexture(gl.TEXTURE0 + unit);
      gl.bindTexture(target, tex);
      gl.uniform1i(gl.getUniformLocation(prog, name), unit);
    });
    gl.uniform4fv(gl.getUniformLocation(prog, "uConst"), this.constants);
    gl.uniform4fv(gl.getUniformLocation(prog, "uClass"), this.classConsts);
    gl.uniform4iv(gl.getUniformLocation(prog, "uLevel"), this.levelInfo);
    gl.uniform4iv(gl.getUniformLocation(prog, "uSizes"), this.sizes);
    gl.uniform4fv(gl.getUniformLocation(prog, "uShape"), this.shape);
    gl.uniform1i(gl.getUniformLocation(prog, "uHasFibres"), this.hasFibres ? 1 : 0);
    return units.length;
  }
}

// ---- meshes: a flat swatch and a cloth draped over a ball ----

// A grid of `n × n` vertices over `size × size` mm, placed by `place(u, v) → [x, y, z]` with
// u, v in [0, 1]; normals and ∂p/∂v by differences.
function gridMesh(n, place) {
  const pos = new Float32Array(n * n * 3), nor = new Float32Array(n * n * 3);
  const dpdv = new Float32Array(n * n * 3), uv = new Float32Array(n * n * 2);
  const e = 1e-3;
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  for (let j = 0; j < n; j++) {
    for (let i = 0; i < n; i++) {
      const [u, v] = [i / (n - 1), j / (n - 1)];
      const k = j * n + i;
      const p = place(u, v);
      const du = sub(place(u + e, v), place(u - e, v));
      const dv = sub(place(u, v + e), place(u, v - e));
      const c = [du[1] * dv[2] - du[2] * dv[1], du[2] * dv[0] - du[0] * dv[2], du[0] * dv[1] - du[1] * dv[0]];
      const l = Math.hypot(...c) || 1;
      pos.set(p, 3 * k);
      nor.set(c.map((x) => x / l), 3 * k);
      dpdv.set(dv.map((x) => x / (2 * e)), 3 * k);
      uv.set([u, v], 2 * k);
    }
  }
  const idx = new Uint32Array((n - 1) * (n - 1) * 6);
  let o = 0;
  for (let j = 0; j + 1 < n; j++) {
    for (let i = 0; i + 1 < n; i++) {
      const a = j * n + i, b = a + 1, c = a + n, d = c + 1;
      idx.set([a, b, d, a, d, c], o);
      o += 6;
    }
  }
  return { pos, nor, dpdv, uv, idx };
}

// The swatch: `size` mm square in the x–y plane, its front towards +z.
export function swatch(size) {
  return { size, ...gridMesh(2, (u, v) => [(u - 0.5) * size, (0.5 - v) * size, 0]) };
}

// A cloth `size` mm square dropped over a ball: a cap on the ball, and the rest falling in
// folds (eight of them), its front outwards.
export function drape(size) {
  const R = size * 0.22, cap = R * 0.85;
  return {
    size,
    ...gridMesh(160, (u, v) => {
      const x = (u - 0.5) * size, y = (0.5 - v) * size;
      const r = Math.hypot(x, y), th = Math.atan2(y, x);
      if (r <= cap) return [x, y, Math.sqrt(R * R - r * r)];
      const z0 = Math.sqrt(R * R - cap * cap);
      const s = r - cap;
      const fold = 0.12 * R * Math.sin(8 * th) * Math.min(1, s / (0.6 * R));
      const rho = cap + 0.25 * s * Math.exp(-s / R) + fold;
      return [rho * Math.cos(th), rho * Math.sin(th), z0 - 0.97 * s];
    }),
  };
}

// ---- the view ----

function lookAt(eye, target, up) {
  const sub = (a, b) => a.map((x, i) => x - b[i]);
  const norm = (a) => { const l = Math.hypot(...a); return a.map((x) => x / l); };
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const f = norm(sub(target, eye)), s = norm(cross(f, up)), u = cross(s, f);
  return [s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0, -dot(s, eye), -dot(u, eye), dot(f, eye), 1];
}

function perspective(fovy, aspect, near, far) {
  const f = 1 / Math.tan(fovy / 2), nf = 1 / (near - far);
  return [f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) * nf, -1, 0, 0, 2 * far * near * nf, 0];
}

function multiply(a, b) {
  const out = new Array(16).fill(0);
  for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) for (let k = 0; k < 4; k++) out[c * 4 + r] += a[k * 4 + r] * b[c * 4 + k];
  return out;
}

export class ClothView {
  // `glsl` is cloth.glsl's text.
  constructor(canvas, glsl) {
    const gl = canvas.getContext("webgl2", { antialias: false, preserveDrawingBuffer: true });
    if (!gl) throw new Error("this browser has no WebGL2");
    this.gl = gl;
    this.canvas = canvas;
    this.floatTargets = !!gl.getExtension("EXT_color_buffer_float");
    // Where float textures filter, the class tables are looked up with one filtered fetch.
    this.filtered = !!gl.getExtension("OES_texture_float_linear");
    const defines = this.filtered ? "#define FILTERED_TABLES\n" : "";
    this.prog = program(gl, VERTEX, `#version 300 es\n${defines}${glsl}\n${FRAGMENT_MAIN}`);
    this.checkProg = program(gl, CHECK_VERTEX, `#version 300 es\n${defines}${glsl}\n${CHECK_MAIN}`);
    this.state = {
      mesh: "swatch", azimuth: 0.6, elevation: 0.9, distance: 400,
      sunAzimuth: -0.5, sunElevation: 0.7, back: false, backlight: false, exposure: 1.0,
    };
    this.meshes = {};
    this.textures = null;
    this.frames = 0;
  }

  setCloth(cloth) {
    this.textures = new ClothTextures(this.gl, cloth, this.filtered);
    const [w, h] = this.textures.repeatMm;
    this.repeat = [w, h];
    // A swatch 20 cm square, and a cloth 80 cm square over a ball; their UVs span the cloth, at
    // true scale.
    for (const [name, make, size] of [["swatch", swatch, 200], ["drape", drape, 800]]) {
      if (!this.meshes[name]) {
        const mesh = make(size);
        this.meshes[name] = { ...this.upload(mesh), size, mesh };
      }
    }
  }

  upload(m) {
    const gl = this.gl;
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    for (const [name, data, size] of [["aPos", m.pos, 3], ["aNormal", m.nor, 3], ["aDpdv", m.dpdv, 3], ["aUv", m.uv, 2]]) {
      const b = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, b);
      gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
      const loc = gl.getAttribLocation(this.prog, name);
      gl.enableVertexAttribArray(loc);
      gl.vertexAttribPointer(loc, size, gl.FLOAT, false, 0, 0);
    }
    const ib = gl.createBuffer();
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, ib);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, m.idx, gl.STATIC_DRAW);
    gl.bindVertexArray(null);
    return { vao, count: m.idx.length };
  }

  // What the camera turns about: the swatch's centre, or the draped cloth's middle.
  target() {
    return this.state.mesh === "drape" ? [0, 0, -0.1 * this.meshes.drape.size] : [0, 0, 0];
  }

  eye() {
    const s = this.state;
    const target = this.target();
    const ce = Math.cos(s.elevation);
    const d = s.distance;
    return [target[0] + d * ce * Math.sin(s.azimuth), target[1] - d * ce * Math.cos(s.azimuth), target[2] + d * Math.sin(s.elevation)];
  }

  // The light of the current state: the sun (towards it, and its irradiance), the sky's
  // radiance, and the backlight panel's (black when off). In backlight the sun is below.
  lighting() {
    const s = this.state;
    const ce = Math.cos(s.sunElevation);
    const sun = [ce * Math.cos(s.sunAzimuth), ce * Math.sin(s.sunAzimuth), Math.sin(s.sunElevation)];
    return {
      sunDir: s.backlight ? [sun[0], sun[1], -sun[2]] : sun,
      sun: s.backlight ? [0.6, 0.6, 0.6] : [2.2, 2.1, 2.0],
      sky: s.backlight ? [0.04, 0.045, 0.05] : [0.22, 0.24, 0.28],
      panel: s.backlight ? [1.6, 1.55, 1.5] : [0, 0, 0],
    };
  }

  // What the path-traced still of this view needs (render-worker.js), at `width × height`.
  stillRequest(width, height) {
    const s = this.state;
    const m = this.meshes[s.mesh];
    const l = this.lighting();
    return {
      mesh: { pos: m.mesh.pos, nor: m.mesh.nor, uv: m.mesh.uv, idx: m.mesh.idx, size: m.size },
      eye: this.eye(), target: this.target(), fovDeg: (FOV * 180) / Math.PI, width, height,
      light: [...l.sunDir, ...l.sun, ...l.sky, ...l.panel], exposure: s.exposure,
    };
  }

  render() {
    const gl = this.gl;
    if (!this.textures) return;
    const s = this.state;
    const [w, h] = [this.canvas.width, this.canvas.height];
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.viewport(0, 0, w, h);
    // The background is what lies behind the cloth: the sky, or the lit panel.
    const light = this.lighting();
    const behind = s.backlight ? light.panel : light.sky;
    const shown = behind.map((x) => toSrgb(filmic(x * s.exposure)));
    gl.clearColor(shown[0], shown[1], shown[2], 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    gl.disable(gl.CULL_FACE);
    gl.useProgram(this.prog);
    this.textures.bind(this.prog);
    const eye = this.eye();
    const target = this.target();
    const view = lookAt(eye, target, [0, 0, 1]);
    const proj = perspective(FOV, w / h, Math.max(0.05, s.distance * 0.01), s.distance * 10 + 500);
    const u = (n) => gl.getUniformLocation(this.prog, n);
    gl.uniformMatrix4fv(u("uViewProj"), false, multiply(proj, view));
    const m = this.meshes[s.mesh];
    gl.uniform2fv(u("uMmPerUv"), [m.size, m.size]);
    gl.uniform3fv(u("uEye"), eye);
    gl.uniform3fv(u("uSunDir"), light.sunDir);
    gl.uniform3fv(u("uSun"), light.sun);
    gl.uniform3fv(u("uSky"), light.sky);
    gl.uniform3fv(u("uPanel"), light.panel);
    gl.uniform3fv(u("uBackground"), light.sky);
    gl.uniform1f(u("uExposure"), s.exposure);
    gl.uniform1i(u("uSwapSides"), s.back ? 1 : 0);
    gl.bindVertexArray(m.vao);
    gl.drawElements(gl.TRIANGLES, m.count, gl.UNSIGNED_INT, 0);
    gl.bindVertexArray(null);
    this.frames++;
  }

  // Evaluate `pairs` (six numbers a pair: wo, wi) in the shader, at fabric point `xy` mm of
  // `side` for a round footprint of `radius` mm, by `mode` (0 distant, 1 close-up, 2 blend):
  // RGB, three numbers a pair, read back from a float target.
  checkShader(pairs, side, xy, radius, mode) {
    const gl = this.gl;
    if (!this.floatTargets) throw new Error("no float render targets (EXT_color_buffer_float)");
    const n = pairs.length / 6;
    const width = Math.min(n, 256), height = Math.ceil(n / width);
    const texW = 512, texH = Math.ceil((2 * n) / texW);
    const data = new Float32Array(texW * texH * 4);
    for (let k = 0; k < n; k++) {
      data.set([pairs[6 * k], pairs[6 * k + 1], pairs[6 * k + 2], 0], 8 * k);
      data.set([pairs[6 * k + 3], pairs[6 * k + 4], pairs[6 * k + 5], 0], 8 * k + 4);
    }
    const input = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, input);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, texW, texH, 0, gl.RGBA, gl.FLOAT, data);
    nearest(gl, gl.TEXTURE_2D);
    const target = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, target);
    gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA32F, width, height);
    const fb = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, target, 0);
    gl.viewport(0, 0, width, height);
    gl.disable(gl.DEPTH_TEST);
    gl.useProgram(this.checkProg);
    const units = this.textures.bind(this.checkProg);
    gl.activeTexture(gl.TEXTURE0 + units);
    gl.bindTexture(gl.TEXTURE_2D, input);
    const u = (name) => gl.getUniformLocation(this.checkProg, name);
    gl.uniform1i(u("uPairs"), units);
    gl.uniform1i(u("uMode"), mode);
    gl.uniform1i(u("uCheckSide"), side);
    gl.uniform2fv(u("uCheckXY"), xy);
    gl.uniform1f(u("uRadius"), radius);
    gl.uniform1i(u("uWidth"), width);
    const quad = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, quad);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 3, -1, -1, 3]), gl.STATIC_DRAW);
    const loc = gl.getAttribLocation(this.checkProg, "aPos");
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    gl.enableVertexAttribArray(loc);
    gl.vertexAttribPointer(loc, 2, gl.FLOAT, false, 0, 0);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    gl.bindVertexArray(null);
    const out = new Float32Array(width * height * 4);
    gl.readPixels(0, 0, width, height, gl.RGBA, gl.FLOAT, out);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    for (const t of [input, target]) gl.deleteTexture(t);
    gl.deleteFramebuffer(fb);
    gl.deleteBuffer(quad);
    gl.deleteVertexArray(vao);
    const rgb = new Float32Array(3 * n);
    for (let k = 0; k < n; k++) rgb.set(out.subarray(4 * k, 4 * k + 3), 3 * k);
    return rgb;
  }
}
