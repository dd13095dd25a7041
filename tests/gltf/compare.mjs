// The bake in a real viewer, side by side with drawloom's own render.
//
//   node compare.mjs VIEWS.json
//
// VIEWS.json: {"views": [{name, gltf, drawloom_png, out_png, width, height, camera, light,
// sky, cells?}]}, with absolute paths; a server on 127.0.0.1 serves them and this folder. For each view, three.js
// renders the glTF in headless Chromium (Debian's, driven by playwright-core); the page's
// picture is saved as out_png; and one JSON line reports, against drawloom's picture:
//   delta_e: CIE76 ΔE between the mean colours (CIELAB, D65) of the two pictures;
//   correlation: Pearson's r of luminance over 4 × 4 pixel blocks;
//   cell_correlation: with `cells`, Pearson's r of the mean luminance of each cell of the weave
//     (each pixel placed on the cloth by its ray), where cells are at least 2 × 2 pixels;
//   contrast_three, contrast_drawloom: with `cells.class` (the self-design check), the
//     Michelson contrast (Lw − Lf)/(Lw + Lf) of mean luminance between the warp-faced and
//     weft-faced blocks.
import { readFile, writeFile } from "node:fs/promises";
import { createServer } from "node:http";
import { extname, join, normalize } from "node:path";
import { chromium } from "playwright-core";

const config = JSON.parse(await readFile(process.argv[2], "utf8"));
const here = new URL(".", import.meta.url).pathname;
const types = { ".html": "text/html", ".js": "text/javascript", ".mjs": "text/javascript",
  ".json": "application/json", ".gltf": "model/gltf+json", ".glb": "model/gltf-binary",
  ".bin": "application/octet-stream", ".png": "image/png" };
const server = createServer(async (req, res) => {
  try {
    const path = normalize(decodeURIComponent(new URL(req.url, "http://x").pathname));
    const body = await readFile(path);
    res.writeHead(200, { "content-type": types[extname(path)] ?? "application/octet-stream" });
    res.end(body);
  } catch {
    res.writeHead(404);
    res.end();
  }
});
await new Promise((ok) => server.listen(0, "127.0.0.1", ok));
const base = `http://127.0.0.1:${server.address().port}`;
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  args: ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"],
});
let failed = false;
try {
  for (const view of config.views) {
    const page = await browser.newPage({ viewport: { width: view.width, height: view.height } });
    const errors = [];
    page.on("pageerror", (e) => errors.push(String(e)));
    await page.goto(`${base}${join(here, "viewer.html")}?view=${encodeURIComponent(JSON.stringify(view))}`);
    await page.waitForFunction(() => window.rendered || window.failed, null, { timeout: 120000 });
    const fail = await page.evaluate(() => window.failed);
    if (fail || errors.length) throw new Error(`${view.name}: ${fail ?? errors.join("; ")}`);
    const shot = await page.locator("#view").screenshot();
    await writeFile(view.out_png, shot);
    const result = await page.evaluate(measure, { view, drawloom: view.drawloom_png, three: "data:image/png;base64," + shot.toString("base64") });
    console.log(JSON.stringify({ name: view.name, ...result }));
    await page.close();
  }
} catch (e) {
  console.error(String(e));
  failed = true;
} finally {
  await browser.close();
  server.close();
}
process.exit(failed ? 1 : 0);

// Runs in the page: both pictures' pixels, and the figures.
async function measure({ view, drawloom, three }) {
  const pixels = async (src) => {
    const img = new Image();
    img.src = src;
    await img.decode();
    const c = new OffscreenCanvas(view.width, view.height);
    const g = c.getContext("2d");
    g.drawImage(img, 0, 0, view.width, view.height);
    return g.getImageData(0, 0, view.width, view.height).data;
  };
  const [a, b] = [await pixels(three), await pixels(drawloom)];
  const lin = (v) => { v /= 255; return v <= 0.04045 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4; };
  const n = view.width * view.height;
  const mean = (p) => {
    const m = [0, 0, 0];
    for (let i = 0; i < n; i++) for (let k = 0; k < 3; k++) m[k] += lin(p[4 * i + k]) / n;
    return m;
  };
  const lab = ([r, g, bl]) => {
    const x = (0.4124 * r + 0.3576 * g + 0.1805 * bl) / 0.95047;
    const y = 0.2126 * r + 0.7152 * g + 0.0722 * bl;
    const z = (0.0193 * r + 0.1192 * g + 0.9505 * bl) / 1.08883;
    const f = (t) => (t > 216 / 24389 ? Math.cbrt(t) : (24389 / 27 * t + 16) / 116);
    return [116 * f(y) - 16, 500 * (f(x) - f(y)), 200 * (f(y) - f(z))];
  };
  const [la, lb] = [lab(mean(a)), lab(mean(b))];
  const delta_e = Math.hypot(la[0] - lb[0], la[1] - lb[1], la[2] - lb[2]);
  const lum = (p, i) => 0.2126 * lin(p[4 * i]) + 0.7152 * lin(p[4 * i + 1]) + 0.0722 * lin(p[4 * i + 2]);
  const blocks = (p) => {
    const out = [];
    for (let by = 0; by + 4 <= view.height; by += 4)
      for (let bx = 0; bx + 4 <= view.width; bx += 4) {
        let s = 0;
        for (let y = by; y < by + 4; y++) for (let x = bx; x < bx + 4; x++) s += lum(p, y * view.width + x);
        out.push(s / 16);
      }
    return out;
  };
  const [ba, bb] = [blocks(a), blocks(b)];
  const avg = (v) => v.reduce((s, x) => s + x, 0) / v.length;
  const [ma, mb] = [avg(ba), avg(bb)];
  let sab = 0, saa = 0, sbb = 0;
  for (let i = 0; i < ba.length; i++) {
    sab += (ba[i] - ma) * (bb[i] - mb);
    saa += (ba[i] - ma) ** 2;
    sbb += (bb[i] - mb) ** 2;
  }
  const result = { delta_e, correlation: sab / Math.sqrt(saa * sbb), lab_three: la, lab_drawloom: lb };
  if (view.cells) {
    // Each pixel's ray meets the cloth's plane (z = 0): the cell it sees.
    const c = view.camera;
    const sub = (u, v) => u.map((x, i) => x - v[i]);
    const cross = (u, v) => [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    const unit = (u) => { const l = Math.hypot(...u); return u.map((x) => x / l); };
    const fwd = unit(sub(c.look_at, c.position));
    const right = unit(cross(fwd, c.up));
    const up = cross(right, fwd);
    const t = Math.tan((c.fov * Math.PI) / 360);
    const aspect = view.width / view.height;
    const cl = view.cells;
    const sums = { warp: [0, 0, 0], weft: [0, 0, 0] };
    const perCell = new Map();
    for (let y = 0; y < view.height; y++)
      for (let x = 0; x < view.width; x++) {
        const sx = ((x + 0.5) / view.width * 2 - 1) * t * aspect;
        const sy = (1 - (y + 0.5) / view.height * 2) * t;
        const d = [0, 1, 2].map((k) => fwd[k] + sx * right[k] + sy * up[k]);
        if (d[2] >= 0) continue;
        const s = -c.position[2] / d[2];
        const px = c.position[0] + s * d[0], py = c.position[1] + s * d[1];
        // Fabric millimetres from the plane's corner (u = v = 0).
        const xm = (px - cl.origin[0]) * 1000, ym = (py - cl.origin[1]) * 1000;
        const i = Math.floor(xm / cl.pitch_mm[0]), j = Math.floor(ym / cl.pitch_mm[1]);
        const [la_, lb_] = [lum(a, y * view.width + x), lum(b, y * view.width + x)];
        const key = `${i},${j}`;
        const cell = perCell.get(key) ?? [0, 0, 0];
        cell[0] += la_; cell[1] += lb_; cell[2] += 1;
        perCell.set(key, cell);
        if (!cl.class) continue;
        const e = ((i % cl.ends) + cl.ends) % cl.ends, p = ((j % cl.picks) + cl.picks) % cl.picks;
        const k = cl.class[p][e];
        if (k === 0) continue;
        const side = k > 0 ? "warp" : "weft";
        sums[side][0] += la_;
        sums[side][1] += lb_;
        sums[side][2] += 1;
      }
    // The weave's pattern cell by cell, where cells are at least 2 × 2 pixels.
    const cells = [...perCell.values()].filter((v) => v[2] >= 4);
    if (cells.length >= 16) {
      const ca = cells.map((v) => v[0] / v[2]), cb = cells.map((v) => v[1] / v[2]);
      const [m1, m2] = [avg(ca), avg(cb)];
      let s12 = 0, s11 = 0, s22 = 0;
      for (let q = 0; q < ca.length; q++) {
        s12 += (ca[q] - m1) * (cb[q] - m2);
        s11 += (ca[q] - m1) ** 2;
        s22 += (cb[q] - m2) ** 2;
      }
      result.cell_correlation = s12 / Math.sqrt(s11 * s22);
      result.cells = cells.length;
    }
    if (cl.class) {
      const michelson = (w, f, k) => (w[k] / w[2] - f[k] / f[2]) / (w[k] / w[2] + f[k] / f[2]);
      result.contrast_three = michelson(sums.warp, sums.weft, 0);
      result.contrast_drawloom = michelson(sums.warp, sums.weft, 1);
      result.block_pixels = [sums.warp[2], sums.weft[2]];
    }
  }
  return result;
}
