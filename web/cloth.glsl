// drawloom's cloth model in GLSL ES 3.0: the distant model (crates/drawloom-cloth/src/distant.rs),
// the close-up model (closeup.rs), the stray fibres and the blend (material.rs), term for term,
// on the tables that drawloom_cloth::gpu exports (its module documentation gives every layout).
// The browser test evaluates a grid of directions here and in the crate (WASM) and holds the two
// within 2 %. Directions are in the local frame of the crate's BSDF contract: x the warp, z out of
// the side shaded; wo to the viewer, wi to the light; values without the cosine.

precision highp float;
precision highp int;
precision highp sampler2D;
precision highp sampler2DArray;

uniform sampler2DArray uClassD;   // d_nodes², layers side * 8 + quad
uniform sampler2DArray uClassDir; // dir_nodes², layers side * 4 + quad
uniform sampler2DArray uFlatWeftD; // d_nodes², a layer per side: the flat weft's [D̄, Σ D n]
uniform sampler2D uFacetD;        // 1025 × 2 (R)
uniform sampler2D uFacetAlbedo;   // sines × (cosines × 2) (RG)
uniform sampler2DArray uMaps;     // the pyramid's atlas, layers side * 7 + quad
uniform sampler2D uStarts;        // row 2L: level L's column starts, row 2L + 1: its row starts
uniform sampler2D uThreads;       // rows: ends' (centre, half thickness), colours; picks' the same
uniform sampler2D uUp;            // the drawdown, ends × picks (R): 1 where the end is up
uniform vec4 uShape[4];           // the yarn's shape (yarn.rs: YarnShape::gpu_constants)
uniform sampler2DArray uFibres;   // the stray fibres' mask, a layer per side (R, 0 or 1)
uniform vec4 uConst[7];           // drawloom_cloth::gpu::CONSTANT_NAMES
uniform vec4 uClass[20];          // per side: 1/(1 − Ē) [warp, weft], mean(X_j) [warp, weft] × 4
uniform ivec4 uLevel[16];         // per level: atlas x, atlas y, width, height
uniform ivec4 uSizes;             // d_nodes, dir_nodes, albedo cosines, albedo sines
uniform bool uHasFibres;

const float PI = 3.14159265358979;

#define WARP_DEPTH uConst[0].x
#define FIBRE_KR uConst[0].y
#define HG_NORM uConst[0].z
#define DEPTH_CELLS uConst[0].w
#define SLANT_LN_T uConst[1].x
#define SLANT_INV_MEAN uConst[1].y
#define SLANT_INV_REST uConst[1].z
#define CELL_MM uConst[1].w
#define HG_G1 uConst[2].x
#define HG_G2 uConst[2].y
#define HG_W uConst[2].z
#define PROBE_STEP_MM uConst[2].w
#define NEAR_CELLS uConst[3].z
#define FAR_CELLS uConst[3].w
#define MEAN_COS(p) ((p) == 0 ? uConst[5].x : uConst[5].y)
#define FIBRE_PERIOD_MM uConst[5].z
#define DEPTH_MM uConst[5].w
#define REPEAT_MM uConst[6].xy
#define LEVELS int(uConst[6].z)

float fibreCover(int side) { return side == 0 ? uConst[3].x : uConst[3].y; }
float specular(int p) { return p == 0 ? uConst[4].x : uConst[4].z; }
float specularTint(int p) { return p == 0 ? uConst[4].y : uConst[4].w; }

// ---- shared pieces (lib.rs, microfacet.rs) ----

vec3 normalizeOrZero(vec3 v) {
  float l = length(v);
  return l > 0.0 ? v / l : vec3(0.0);
}

float schlickWeight(float c) {
  float m = clamp(1.0 - c, 0.0, 1.0);
  float m2 = m * m;
  return m2 * m2 * m;
}

vec3 schlick(vec3 f0, float c) { return f0 + (vec3(1.0) - f0) * schlickWeight(c); }

// A thread's base reflectance for colour c of yarn p.
vec3 baseReflectance(vec3 c, int p) { return specular(p) * mix(vec3(1.0), c, specularTint(p)); }

float slantThrough(float cosine) { return exp(SLANT_LN_T * (1.0 / max(abs(cosine), 1e-3) - 1.0)); }
float slantTransmitted(float so, float si) { return so * si * SLANT_INV_MEAN; }
float slantTurnedBack(float so, float si) { return (1.0 - so) * (1.0 - si) * SLANT_INV_REST; }

float hgLobe(float g, float c) {
  float x = max(1.0 + g * g - 2.0 * g * c, 1e-6);
  return (1.0 - g * g) / (x * sqrt(x));
}
float hgEval(float c) { return HG_W * hgLobe(HG_G1, c) + (1.0 - HG_W) * hgLobe(HG_G2, c); }

float warpSeen(float depth, vec3 w) {
  if (depth <= 0.0) return 1.0;
  return 1.0 - min(depth * abs(w.x) / max(w.z, 1e-6), 1.0);
}

// ---- the class tables (yarn.rs: DiskTable) ----

struct Cell { ivec2 ij; vec2 t; };

Cell diskCell(vec3 w, int g) {
  float k = inversesqrt(1.0 + clamp(w.z, 0.0, 1.0));
  float s = float(g - 1) * 0.5;
  vec2 f = clamp((w.xy * k + 1.0) * s, 0.0, float(g - 1) - 1e-4);
  ivec2 ij = ivec2(f);
  return Cell(ij, f - vec2(ij));
}

// Bilinear between the four nodes about a cell point: the texture unit's filter where float
// textures filter (FILTERED_TABLES: one fetch, its weights to the unit's sub-texel precision),
// else four fetches mixed here as the crate mixes them.
vec4 bilinear(sampler2DArray tex, Cell c, int layer) {
#ifdef FILTERED_TABLES
  vec2 uv = (vec2(c.ij) + c.t + 0.5) / vec2(textureSize(tex, 0).xy);
  return texture(tex, vec3(uv, float(layer)));
#endif
  vec4 a = texelFetch(tex, ivec3(c.ij, layer), 0);
  vec4 b = texelFetch(tex, ivec3(c.ij + ivec2(1, 0), layer), 0);
  vec4 d = texelFetch(tex, ivec3(c.ij + ivec2(0, 1), layer), 0);
  vec4 e = texelFetch(tex, ivec3(c.ij + ivec2(1, 1), layer), 0);
  vec4 lo = a + (b - a) * c.t.x;
  vec4 hi = d + (e - d) * c.t.x;
  return lo + (hi - lo) * c.t.y;
}

// Every class's [Ē, r] for one direction: [warp, weft] quads.
struct Dir { vec4 e[2]; vec4 r[2]; };

Dir classDirs(int side, vec3 w) {
  Cell c = diskCell(w, uSizes.y);
  int l = side * 4;
  Dir d;
  d.e[0] = bilinear(uClassDir, c, l);
  d.e[1] = bilinear(uClassDir, c, l + 1);
  d.r[0] = bilinear(uClassDir, c, l + 2);
  d.r[1] = bilinear(uClassDir, c, l + 3);
  return d;
}

// Four classes' (lobe, body per unit colour, body per unit crossing colour): population `pq`
// (0 warp, 1 weft), its segments side by side (distant.rs: ClassMix::responses).
struct Half { vec4 spec; vec4 bodyC; vec4 bodyX; };

Half classResponses(int side, int pq, vec3 wo, vec3 wi, vec3 h, float oh, float back, Dir ao, Dir ai) {
  Half r;
  r.spec = vec4(0.0);
  if (oh > 0.0) {
    Cell c = diskCell(h, uSizes.x);
    int l = side * 8 + pq;
    vec4 d = bilinear(uClassD, c, l);
    vec4 nx = bilinear(uClassD, c, l + 2);
    vec4 ny = bilinear(uClassD, c, l + 4);
    vec4 nz = bilinear(uClassD, c, l + 6);
    vec4 no = nx * wo.x + ny * wo.y + nz * wo.z;
    vec4 ni = nx * wi.x + ny * wi.y + nz * wi.z;
    vec4 nh = nx * h.x + ny * h.y + nz * h.z;
    vec4 m = min(ao.r[pq], ai.r[pq]);
    vec4 g = min(2.0 * nh * (1.0 / max(oh, 1e-6)) * min(no, ni), vec4(1.0));
    vec4 lobe = g / (4.0 * max(no, vec4(wo.z)) * max(ni, vec4(wi.z)));
    vec4 faces = vec4(greaterThan(no, vec4(0.0))) * vec4(greaterThan(ni, vec4(0.0))) *
                 vec4(greaterThan(nh, vec4(0.0)));
    r.spec = faces * d * m * lobe;
  }
  int k = side * 10;
  vec4 coupling = (1.0 - ao.e[pq]) * (1.0 - ai.e[pq]) * uClass[k + pq];
  r.bodyC = coupling * (uClass[k + 2 + pq] + uClass[k + 4 + pq] * back);
  r.bodyX = coupling * (uClass[k + 6 + pq] + uClass[k + 8 + pq] * back);
  return r;
}

// ---- the maps (drawloom-weave maps.rs: lookup_aniso) ----

// Seven quads of a texel (drawloom_cloth::gpu): classes[warp], classes[weft], (warp_color, warp),
// (weft_color, weft), (cross_color, warp_cross), (hider_color, weft_cross), (gap, 0, 0, 0).
struct Texel { vec4 q[7]; };

Texel texelZero() {
  Texel t;
  for (int i = 0; i < 7; i++) t.q[i] = vec4(0.0);
  return t;
}

float startAt(int row, int i) { return texelFetch(uStarts, ivec2(i, row), 0).r; }

// The slot of x in level 0's starts along `axis` (0 columns, 1 rows), x wrapped into the repeat:
// a guess from the mean spacing, walked a few slots (exact at once for an even sett), then a
// binary search where the spacing varies more than that.
int findSlot(int axis, inout float x) {
  int n = axis == 0 ? uLevel[0].z : uLevel[0].w;
  float p = startAt(axis, n);
  x -= p * floor(x / p);
  if (!(x >= 0.0 && x < p)) x = 0.0;
  int g = clamp(int(x / p * float(n)), 0, n - 1);
  for (int it = 0; it < 6; it++) {
    if (startAt(axis, g) > x) g--;
    else if (g + 1 < n && startAt(axis, g + 1) <= x) g++;
    else return g;
  }
  int lo = 0, hi = n - 1;
  for (int it = 0; it < 14; it++) {
    if (lo >= hi) break;
    int mid = (lo + hi + 1) / 2;
    if (startAt(axis, mid) <= x) lo = mid; else hi = mid - 1;
  }
  return lo;
}

void addTexel(inout Texel t, int side, int level, int c, int r, float w) {
  ivec4 l = uLevel[level];
  ivec2 at = l.xy + ivec2(c, r);
  for (int i = 0; i < 7; i++) t.q[i] += w * texelFetch(uMaps, ivec3(at, side * 7 + i), 0);
}

void neighbours(int c, float u, int n, out int a, out int b, out float f) {
  if (u >= 0.0) { a = c; b = (c + 1) % n; f = min(u, 1.0); }
  else { a = (c + n - 1) % n; b = c; f = max(1.0 + u, 0.0); }
}

void addBilinear(inout Texel t, int side, int level, int c0, float x, int r0, float y, float w) {
  ivec4 l = uLevel[level];
  int c = c0 >> level, r = r0 >> level;
  float cs = startAt(2 * level, c), rs = startAt(2 * level + 1, r);
  float u = (x - cs) / (startAt(2 * level, c + 1) - cs) - 0.5;
  float v = (y - rs) / (startAt(2 * level + 1, r + 1) - rs) - 0.5;
  int ca, cb, ra, rb;
  float fu, fv;
  neighbours(c, u, l.z, ca, cb, fu);
  neighbours(r, v, l.w, ra, rb, fv);
  addTexel(t, side, level, ca, ra, w * (1.0 - fu) * (1.0 - fv));
  addTexel(t, side, level, cb, ra, w * fu * (1.0 - fv));
  addTexel(t, side, level, ca, rb, w * (1.0 - fu) * fv);
  addTexel(t, side, level, cb, rb, w * fu * fv);
}

void addTrilinear(inout Texel t, int side, vec2 xy, float level, float w) {
  float x = xy.x, y = xy.y;
  int c0 = findSlot(0, x);
  int r0 = findSlot(1, y);
  int lo = int(floor(level));
  float f = level - float(lo);
  if (f > 0.0 && lo + 1 < LEVELS) {
    addBilinear(t, side, lo, c0, x, r0, y, w * (1.0 - f));
    addBilinear(t, side, lo + 1, c0, x, r0, y, w * f);
  } else {
    addBilinear(t, side, lo, c0, x, r0, y, w);
  }
}

float levelFor(float radius) {
  float ratio = max(2.0 * radius / CELL_MM, 1.0);
  return clamp(log2(ratio), 0.0, float(LEVELS - 1));
}

// The maps over an elliptical footprint with semi-axes a and b (mm), by up to eight probes.
Texel lookupAniso(int side, vec2 xy, vec2 a, vec2 b) {
  float la = length(a), lb = length(b);
  vec2 major = la >= lb ? a : b;
  float lmaj = max(la, lb), lmin = min(la, lb);
  float minor = max(lmin, lmaj / 8.0);
  int probes = clamp(int(ceil(lmaj / max(minor, 1e-30))), 1, 8);
  float level = levelFor(minor);
  Texel t = texelZero();
  if (probes == 1) {
    addTrilinear(t, side, xy, level, 1.0);
    return t;
  }
  float w = 1.0 / float(probes);
  for (int k = 0; k < 8; k++) {
    if (k >= probes) break;
    float s = (float(k) + 0.5) / float(probes) * 2.0 - 1.0;
    addTrilinear(t, side, xy + s * major, level, w);
  }
  return t;
}

// ---- the distant model (distant.rs) ----

vec3 meanColour(vec3 c, float f) { return f > 1e-6 ? min(c / f, vec3(1.0)) : vec3(0.0); }

// What the distant model needs of a texel and wo, for any number of wi.
struct DistantOut {
  vec3 colors[2];
  vec3 crossC;
  vec3 hider;
  vec3 fibreAlbedo;
  vec4 w[2];
  Dir ao;
  float so;
};

DistantOut distantOut(int side, Texel t, vec3 wo) {
  DistantOut d;
  d.colors[0] = meanColour(t.q[2].rgb, t.q[2].a);
  d.colors[1] = meanColour(t.q[3].rgb, t.q[3].a);
  d.crossC = meanColour(t.q[4].rgb, t.q[4].a + t.q[5].a);
  d.hider = meanColour(t.q[5].rgb, t.q[2].a);
  d.fibreAlbedo = FIBRE_KR * 0.5 * (max(t.q[2].a, 0.0) * d.colors[0] * (1.0 + d.colors[0]) +
                                    max(t.q[3].a, 0.0) * d.colors[1] * (1.0 + d.colors[1]));
  d.w[0] = max(t.q[0], vec4(0.0));
  d.w[1] = max(t.q[1], vec4(0.0));
  d.ao = classDirs(side, wo);
  d.so = slantThrough(wo.z);
  return d;
}

vec3 distantEvalFrom(int side, DistantOut d, vec3 wo, vec3 wi) {
  if (wo.z <= 0.0 || wi.z == 0.0) return vec3(0.0);
  float cover = fibreCover(side);
  float open = 1.0 - cover;
  if (wi.z > 0.0) {
    float back = slantTurnedBack(d.so, slantThrough(wi.z));
    Dir ai = classDirs(side, wi);
    vec3 h = normalizeOrZero(wo + wi);
    float oh = dot(wo, h);
    float seenO = warpSeen(WARP_DEPTH, wo), seenI = warpSeen(WARP_DEPTH, wi);
    float seen = seenO * seenI, hide = (1.0 - seenO) * (1.0 - seenI);
    float hidden = dot(d.w[0], vec4(1.0)) * hide;
    Half warp = classResponses(side, 0, wo, wi, h, oh, back, d.ao, ai);
    Half weft = classResponses(side, 1, wo, wi, h, oh, back, d.ao, ai);
    vec4 w0 = d.w[0] * seen;
    vec3 out_ = dot(w0, warp.spec) * schlick(baseReflectance(d.colors[0], 0), oh) +
                (dot(w0, warp.bodyC) / PI) * d.colors[0] + (dot(w0, warp.bodyX) / PI) * d.crossC;
    out_ += dot(d.w[1], weft.spec) * schlick(baseReflectance(d.colors[1], 1), oh) +
            (dot(d.w[1], weft.bodyC) / PI) * d.colors[1] + (dot(d.w[1], weft.bodyX) / PI) * d.crossC;
    if (hidden > 0.0) {
      // The hidden warp is seen as flat weft (segment 1) in the colour of the picks beside it.
      out_ += hidden * (weft.spec.y * schlick(baseReflectance(d.hider, 1), oh) +
                        (weft.bodyC.y / PI) * d.hider + (weft.bodyX.y / PI) * d.crossC);
    }
    return open * out_ + (cover / PI) * d.fibreAlbedo;
  }
  // Through the threads: what the yarn lets through, less what the lobes took on the way out.
  int k = side * 10;
  vec3 through = vec3(0.0);
  for (int p = 0; p < 2; p++) {
    vec4 pass = d.w[p] * (1.0 - d.ao.e[p]);
    through += dot(pass, uClass[k + 4 + p]) * d.colors[p] + dot(pass, uClass[k + 8 + p]) * d.crossC;
  }
  float c = dot(-wi, wo);
  float slant = slantTransmitted(d.so, slantThrough(wi.z));
  return open * through * (hgEval(c) * HG_NORM * slant / PI);
}

vec3 distantEval(int side, Texel t, vec3 wo, vec3 wi) {
  return distantEvalFrom(side, distantOut(side, t, wo), wo, wi);
}

// The open fraction of the gaps seen along −wo (distant.rs: gap_open).
float gapOpen(float gapSide, vec3 wo) {
  if (gapSide <= 0.0 || wo.z <= 0.0) return 0.0;
  float tanT = sqrt(max(1.0 - wo.z * wo.z, 0.0)) / max(wo.z, 1e-6);
  float horiz = max(length(wo.xy), 1e-12);
  float shift = DEPTH_CELLS * tanT;
  return max(gapSide - shift * abs(wo.x / horiz), 0.0) * max(gapSide - shift * abs(wo.y / horiz), 0.0);
}

// ---- the point query (drawloom-weave maps.rs: query) and the yarn's shape (yarn.rs) ----

#define ENDS uLevel[0].z
#define PICKS uLevel[0].w

bool upAt(int i, int j) { return texelFetch(uUp, ivec2(i, j), 0).r > 0.5; }

float offsetIn(float d, float h) { return h > 0.0 ? clamp(d / h, -1.0, 1.0) : 0.0; }

// What is at a point: the thread seen, where across and along its cell, and its segment (0 rise,
// 1 flat, 2 dive, 3 dip); the thread beneath at a crossing; the cell's two colours.
struct Query {
  bool visible;
  bool single;        // beside a gap: no crossing thread beneath
  int pop;            // 0 warp, 1 weft
  int segment;
  float across;
  float alongCell;
  vec3 color;
  bool hasBelow;
  vec3 below;
  vec3 cellWarp;
  vec3 cellWeft;
};

Query pointQuery(int side, vec2 xy) {
  float x = xy.x, y = xy.y;
  int i = findSlot(0, x);
  int j = findSlot(1, y);
  vec4 wg = texelFetch(uThreads, ivec2(i, 0), 0);
  vec3 wc = texelFetch(uThreads, ivec2(i, 1), 0).rgb;
  vec4 fg = texelFetch(uThreads, ivec2(j, 2), 0);
  vec3 fc = texelFetch(uThreads, ivec2(j, 3), 0).rgb;
  float dx = x - wg.x, dy = y - fg.x;
  bool onWarp = abs(dx) <= wg.y, onWeft = abs(dy) <= fg.y;
  bool front = side == 0;
  bool warpTop = upAt(i, j) == front;
  Query q;
  q.cellWarp = wc;
  q.cellWeft = fc;
  q.visible = onWarp || onWeft;
  q.single = onWarp != onWeft;
  q.hasBelow = onWarp && onWeft;
  q.below = warpTop ? fc : wc;
  bool warpSeen = onWarp && (!onWeft || warpTop);
  bool onTop = warpSeen == warpTop;
  bool first, last;
  if (warpSeen) {
    q.pop = 0;
    q.color = wc;
    q.across = offsetIn(dx, wg.y);
    float half_ = 0.5 * (startAt(1, j + 1) - startAt(1, j));
    q.alongCell = offsetIn(dy, half_);
    first = upAt(i, (j + PICKS - 1) % PICKS) != front;
    last = upAt(i, (j + 1) % PICKS) != front;
  } else {
    q.pop = 1;
    q.color = fc;
    q.across = offsetIn(dy, fg.y);
    float half_ = 0.5 * (startAt(0, i + 1) - startAt(0, i));
    q.alongCell = offsetIn(dx, half_);
    first = upAt((i + ENDS - 1) % ENDS, j) == front;
    last = upAt((i + 1) % ENDS, j) == front;
  }
  q.segment = !onTop ? 3 : q.alongCell < 0.0 ? (first ? 0 : 1) : (last ? 2 : 1);
  return q;
}

float fibreDensity(float density, float u, float phase) {
  float path = sqrt(max(1.0 - u * u, 0.0));
  return density * (0.35 + 0.65 * path) * (1.0 + 0.25 * cos(2.0 * PI * phase));
}

// The yarn at a point (yarn.rs: YarnShape::point): its frame's rows, the shadow mask, the
// transmittance.
struct YarnPoint { mat3 frameT; float mask; float t; };

YarnPoint yarnPoint(int segment, int p, float u, float c, bool single, vec3 axis, vec3 across) {
  u = clamp(u, -1.0, 1.0);
  c = clamp(c, -1.0, 1.0);
  float e = abs(c);
  float crimp = uShape[0].z, shadow = uShape[0].w;
  float alpha = uShape[0][p] * asin(u);
  float beta = segment == 1 ? 0.0 : segment == 3 ? -crimp * c : crimp * c;
  float sa = sin(alpha), ca = cos(alpha), sb = sin(beta), cb = cos(beta);
  vec3 nt = normalize(vec3(0.0, 0.0, ca * cb) + across * sa + axis * (ca * sb));
  vec3 at = normalize(axis - dot(axis, nt) * nt);
  vec3 right = cross(at, nt);
  vec3 fibre = normalize(at * uShape[1][p] + right * uShape[1][2 + p]);
  YarnPoint y;
  y.frameT = transpose(mat3(fibre, cross(nt, fibre), nt));
  float ends = segment == 1 ? 1.0 : segment == 3 ? 1.0 - 0.8 * shadow
                                                   : 1.0 - shadow * (1.0 - smoothstep(0.0, 1.0, 1.0 - e));
  float besideGap = single ? 1.0 - 0.3 * shadow : 1.0;
  float u2 = u * u;
  float edges = 1.0 - 0.5 * shadow * u2 * u2;
  float phase = uShape[2][p] * e + 0.5 * u;
  y.mask = clamp(ends * besideGap * edges, 0.0, 1.0);
  y.t = exp(-uShape[2][2 + p] * fibreDensity(uShape[3][p], u, phase));
  return y;
}

// ---- the close-up model (closeup.rs) ----

// Everything the close-up model needs at a point (material.rs: close_up).
struct Point {
  bool thread;
  int pop;
  mat3 frameT;
  float mask;
  vec3 bodyR;
  vec3 bodyT;
  float invRest;
  vec3 color;
  bool hides;
  vec3 hider;   // the cell's pick, which hides a warp point at a slant
  vec3 hiderCross;
};

Point closeUpPoint(int side, vec2 xy) {
  Query q = pointQuery(side, xy);
  Point pt;
  pt.thread = q.visible;
  if (!q.visible) return pt;
  float sx = side == 0 ? 1.0 : -1.0;
  vec3 axis = q.pop == 0 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, sx, 0.0);
  vec3 across = q.pop == 0 ? vec3(0.0, sx, 0.0) : vec3(1.0, 0.0, 0.0);
  YarnPoint y = yarnPoint(q.segment, q.pop, q.across, q.alongCell, q.single, axis, across);
  vec3 color = min(q.color, vec3(1.0));
  // The body (yarn.rs: body_factors): what the yarn reflects and lets through.
  float bm = 1.0 - 0.5 * (1.0 - y.mask);
  vec4 x = vec4(bm * (1.0 - y.t), bm * y.t, 0.0, 0.0);
  vec3 crossC = vec3(0.0);
  if (q.hasBelow) {
    float r = 1.0 - y.t, d = max(1.0 - r * r, 1e-6);
    x = vec4(bm * (1.0 - y.t), 0.0, bm * y.t * y.t * r / d, bm * y.t * y.t / d);
    crossC = color * min(q.below, vec3(1.0));
  }
  pt.pop = q.pop;
  pt.frameT = y.frameT;
  pt.mask = y.mask;
  pt.bodyR = color * x.x + crossC * x.z;
  pt.bodyT = color * x.y + crossC * x.w;
  pt.invRest = uClass[side * 10 + q.pop][q.segment];
  pt.color = color;
  pt.hides = q.pop == 0 && WARP_DEPTH > 0.0;
  pt.hider = min(q.cellWeft, vec3(1.0));
  pt.hiderCross = min(q.cellWarp, vec3(1.0)) * pt.hider;
  return pt;
}

// The share of the point a stray fibre covers: the mask's cells interpolated bilinearly,
// wrapping (material.rs: FibreMask::cover).
float fibreCoverAt(int side, vec2 xy) {
  if (!uHasFibres) return 0.0;
  int n = textureSize(uFibres, 0).x;
  vec2 f = xy * (float(n) / FIBRE_PERIOD_MM) - 0.5;
  vec2 f0 = floor(f);
  vec2 t = f - f0;
  ivec2 i0 = ivec2(f0);
  float v[4];
  for (int k = 0; k < 4; k++) {
    ivec2 ij = i0 + ivec2(k & 1, k >> 1);
    ij = ((ij % n) + n) % n;
    v[k] = texelFetch(uFibres, ivec3(ij, side), 0).r;
  }
  return mix(mix(v[0], v[1], t.x), mix(v[2], v[3], t.x), t.y);
}

float facetD(int p, vec3 h) {
  if (h.z <= 0.0) return 0.0;
  float x = min(abs(h.x), 1.0 - 1e-7) * 1024.0;
  int i = min(int(x), 1023);
  float f = x - float(i);
  return texelFetch(uFacetD, ivec2(i, p), 0).r * (1.0 - f) + texelFetch(uFacetD, ivec2(i + 1, p), 0).r * f;
}

void splitGrid(float x, int n, out int i, out float f) {
  i = min(int(max(x, 0.0)), n - 2);
  f = clamp(x - float(i), 0.0, 1.0);
}

// The Cook–Torrance lobe's albedo for base reflectance f0, seen along l (yarn p's frame).
float facetAlbedo(int p, vec3 l, float f0) {
  int nc = uSizes.z, ns = uSizes.w;
  int c0, p0;
  float fc, fp;
  splitGrid(clamp(l.z, 0.0, 1.0) * float(nc - 1), nc, c0, fc);
  float h2 = dot(l.xy, l.xy);
  float sinY = h2 > 1e-24 ? abs(l.y) / sqrt(h2) : 0.0;
  splitGrid(sinY * float(ns - 1), ns, p0, fp);
  int row = p * nc + c0;
  vec2 a = texelFetch(uFacetAlbedo, ivec2(p0, row), 0).rg;
  vec2 b = texelFetch(uFacetAlbedo, ivec2(p0 + 1, row), 0).rg;
  vec2 c = texelFetch(uFacetAlbedo, ivec2(p0, row + 1), 0).rg;
  vec2 d = texelFetch(uFacetAlbedo, ivec2(p0 + 1, row + 1), 0).rg;
  vec2 e = mix(mix(a, b, fp), mix(c, d, fp), fc);
  return min(f0 * (e.x - e.y) + e.y, 1.0);
}

float lobeBound(int p, mat3 frameT, vec3 w, float f0) {
  vec3 l = frameT * w;
  if (l.z <= 0.0 || w.z <= 0.0) return 0.0;
  return min(l.z / w.z, 1.0) * facetAlbedo(p, l, f0);
}

float cookTorrance(int p, vec3 lo, vec3 li, vec3 h) {
  if (lo.z <= 0.0 || li.z <= 0.0) return 0.0;
  float nh = h.z;
  float oh = max(dot(lo, h), 1e-6), ih = max(dot(li, h), 1e-6);
  float g = min(min(2.0 * nh * lo.z / oh, 2.0 * nh * li.z / ih), 1.0);
  return facetD(p, h) / MEAN_COS(p) * g / (4.0 * li.z * lo.z);
}

// A flat weft of colour `color` over the warp, its crossing colour `cross` (distant.rs: FlatWeft).
vec3 flatWeft(int side, vec3 color, vec3 crossC, Dir ao, vec3 wo, vec3 wi, float back) {
  Dir ai = classDirs(side, wi);
  vec3 h = normalizeOrZero(wo + wi);
  float oh = dot(wo, h);
  float spec = 0.0;
  if (oh > 0.0) {
    vec4 v = bilinear(uFlatWeftD, diskCell(h, uSizes.x), side);
    float d = v.x;
    vec3 n = normalizeOrZero(v.yzw);
    float no = dot(n, wo), ni = dot(n, wi), nh = dot(n, h);
    if (d > 0.0 && no > 0.0 && ni > 0.0 && nh > 0.0) {
      float g = min(2.0 * nh / max(oh, 1e-6) * min(no, ni), 1.0);
      spec = d * g / (4.0 * max(no, wo.z) * max(ni, wi.z)) * min(ao.r[1].y, ai.r[1].y);
    }
  }
  int k = side * 10;
  float coupling = (1.0 - ao.e[1].y) * (1.0 - ai.e[1].y) * uClass[k + 1].y;
  float bc = coupling * (uClass[k + 3].y + uClass[k + 5].y * back);
  float bx = coupling * (uClass[k + 7].y + uClass[k + 9].y * back);
  return spec * schlick(baseReflectance(color, 1), oh) + (bc / PI) * color + (bx / PI) * crossC;
}

// What the close-up model needs of a point and wo, for any number of wi.
struct CloseOut { vec3 lo; float eo; float so; Dir ao; };

CloseOut closeUpOut(int side, Point pt, vec3 wo) {
  CloseOut o;
  if (!pt.thread) return o;
  o.lo = pt.frameT * wo;
  o.eo = lobeBound(pt.pop, pt.frameT, wo, specular(pt.pop));
  o.so = slantThrough(wo.z);
  if (pt.hides) o.ao = classDirs(side, wo);
  return o;
}

vec3 closeUpEvalFrom(int side, Point pt, CloseOut o, float fibre, vec3 wo, vec3 wi) {
  if (wo.z <= 0.0 || !pt.thread) return vec3(0.0);
  int p = pt.pop;
  vec3 f0 = baseReflectance(pt.color, p);
  vec3 fibreAlbedo = FIBRE_KR * pt.color * (1.0 + pt.color) * 0.5;
  float thread = 1.0 - min(fibre, 1.0);
  if (wi.z > 0.0) {
    vec3 li = pt.frameT * wi;
    vec3 spec = vec3(0.0);
    if (o.lo.z > 0.0 && li.z > 0.0) {
      vec3 h = normalizeOrZero(o.lo + li);
      float m = min(o.lo.z / wo.z, 1.0) * min(li.z / wi.z, 1.0);
      spec = m * cookTorrance(p, o.lo, li, h) * schlick(f0, dot(li, h));
    }
    float ei = lobeBound(p, pt.frameT, wi, specular(p));
    float coupling = (1.0 - o.eo) * (1.0 - ei) * pt.invRest;
    float back = slantTurnedBack(o.so, slantThrough(wi.z));
    vec3 own = pt.mask * spec + (pt.bodyR + pt.bodyT * back) * (coupling / PI);
    vec3 seen = own;
    if (pt.hides) {
      float sO = warpSeen(WARP_DEPTH, wo), sI = warpSeen(WARP_DEPTH, wi);
      if (sO * sI < 1.0) {
        seen = sO * sI * own +
               (1.0 - sO) * (1.0 - sI) * flatWeft(side, pt.hider, pt.hiderCross, o.ao, wo, wi, back);
      }
    }
    return thread * seen + (min(fibre, 1.0) / PI) * fibreAlbedo;
  } else if (wi.z < 0.0) {
    float c = dot(-wi, wo);
    return thread * pt.bodyT / PI * hgEval(c) * HG_NORM * (1.0 - o.eo) * slantTransmitted(o.so, slantThrough(wi.z));
  }
  return vec3(0.0);
}

vec3 closeUpEval(int side, Point pt, float fibre, vec3 wo, vec3 wi) {
  return closeUpEvalFrom(side, pt, closeUpOut(side, pt, wo), fibre, wo, wi);
}

// Whether the line of sight along −wo through a gap point stays in the gaps (closeup.rs: GapProbe).
float closeUpPassThrough(int side, vec2 xy, bool thread, vec3 wo) {
  if (wo.z <= 0.0 || thread) return 0.0;
  float sx = side == 0 ? 1.0 : -1.0;
  float k = DEPTH_MM / max(wo.z, 1e-6);
  vec2 d = vec2(-k * wo.y * sx, -k * wo.x);
  float len = length(d);
  if (len > 64.0 * PROBE_STEP_MM) return 0.0;
  int steps = clamp(int(ceil(len / max(PROBE_STEP_MM, 1e-6))), 1, 64);
  for (int i = 1; i <= 64; i++) {
    if (i > steps) break;
    if (pointQuery(side, xy + float(i) / float(steps) * d).visible) return 0.0;
  }
  return 1.0;
}

// ---- the blend (material.rs) ----

float farWeight(float radius) {
  float cells = radius / CELL_MM;
  if (cells <= NEAR_CELLS) return 0.0;
  if (cells >= FAR_CELLS) return 1.0;
  float lo = log2(max(NEAR_CELLS, 1e-6)), hi = log2(FAR_CELLS);
  return smoothstep(0.0, 1.0, (log2(cells) - lo) / max(hi - lo, 1e-6));
}

// Everything a shader needs at one point of the cloth, for any number of directions.
struct ClothPoint {
  int side;
  float far;
  Texel texel;
  Point point;
  float fibre;
  vec2 xy;
};

ClothPoint clothPoint(int side, vec2 xy, vec2 a, vec2 b) {
  ClothPoint c;
  c.side = side;
  c.xy = xy;
  c.far = farWeight(sqrt(length(a) * length(b)));
  c.texel = texelZero();
  if (c.far > 0.0) c.texel = lookupAniso(side, xy, a, b);
  if (c.far < 1.0) c.point = closeUpPoint(side, xy);
  else c.point.thread = false;
  c.fibre = c.far < 1.0 ? fibreCoverAt(side, xy) : 0.0;
  return c;
}

// What both models need of a point and wo, for any number of wi.
struct ClothOut { DistantOut far; CloseOut near; };

ClothOut clothOut(ClothPoint c, vec3 wo) {
  ClothOut o;
  if (c.far > 0.0) o.far = distantOut(c.side, c.texel, wo);
  if (c.far < 1.0) o.near = closeUpOut(c.side, c.point, wo);
  return o;
}

vec3 clothEvalFrom(ClothPoint c, ClothOut o, vec3 wo, vec3 wi) {
  vec3 v = vec3(0.0);
  if (c.far > 0.0) v += c.far * distantEvalFrom(c.side, o.far, wo, wi);
  if (c.far < 1.0) v += (1.0 - c.far) * closeUpEvalFrom(c.side, c.point, o.near, c.fibre, wo, wi);
  return v;
}

vec3 clothEval(ClothPoint c, vec3 wo, vec3 wi) { return clothEvalFrom(c, clothOut(c, wo), wo, wi); }

float clothPassThrough(ClothPoint c, vec3 wo) {
  float v = 0.0;
  if (c.far > 0.0) v += c.far * gapOpen(sqrt(max(c.texel.q[6].x, 0.0)), wo);
  if (c.far < 1.0) v += (1.0 - c.far) * closeUpPassThrough(c.side, c.xy, c.point.thread, wo);
  return v;
}
