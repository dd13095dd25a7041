// The web viewer's 3-D view in headless Chromium (SwiftShader): `node web_3d.mjs DRAWLOOM OUT_DIR`.
//
// Starts `drawloom serve`, opens the page's 3-D view and prints one JSON line:
//  - the shaders against the crate: a grid of (wo, wi) pairs, reflection and transmission,
//    evaluated in the shader (read back from a float target) and in WASM, for the distant model
//    at four footprints, the close-up model at six points and the blend, on both sides, on the
//    built-in draft and on a thick-and-thin fixture (uneven sett);
//  - each view not blank, and changed by turning the light, by the back and by the backlight;
//  - the time of a frame at 1280 × 720 for each view.
// Screenshots of each view go to OUT_DIR.
import { join } from "node:path";
import { repo, withServedPage } from "./served.mjs";

const [drawloom, outDir] = process.argv.slice(2);

// In the page: the shader against WASM over a grid of directions, per case.
function compare() {
  const { view, draft, WebCloth } = window.drawloom;
  const cloth = new WebCloth(draft);
  const dir = (t, p) => [Math.sin(t) * Math.cos(p), Math.sin(t) * Math.sin(p), Math.cos(t)];
  const wos = [], wis = [];
  for (const t of [0.05, 0.35, 0.7, 1.05, 1.3]) for (let k = 0; k < 6; k++) wos.push(dir(t, (k * Math.PI) / 3 + 0.2));
  for (const t of [0.1, 0.5, 0.9, 1.2, 1.45]) for (let k = 0; k < 8; k++) wis.push(dir(t, (k * Math.PI) / 4 + 0.1));
  for (const t of [2.0, 2.6, 3.0]) for (let k = 0; k < 4; k++) wis.push(dir(t, (k * Math.PI) / 2 + 0.3));
  const pairs = [];
  for (const a of wos) for (const b of wis) pairs.push(...a, ...b);
  const dirs = new Float32Array(pairs);
  const [rw, rh] = draft.repeat_mm();
  const cases = [];
  for (const side of [0, 1]) {
    for (const radius of [0.0, 0.3, 2.0, 10.0]) cases.push({ model: "distant", side, xy: [0.37 * rw, 0.61 * rh], radius });
    for (let k = 0; k < 6; k++) {
      cases.push({ model: "close-up", side, xy: [((k * 0.1371 + 0.05) % 1) * rw, ((k * 0.2917 + 0.13) % 1) * rh], radius: 0 });
    }
    cases.push({ model: "blend", side, xy: [0.21 * rw, 0.44 * rh], radius: 1.2 * cloth.constants()[7] });
  }
  const mode = { distant: 0, "close-up": 1, blend: 2 };
  return cases.map((c) => {
    const gpu = view.checkShader(dirs, c.side, c.xy, c.radius, mode[c.model]);
    const back = c.side === 1;
    const cpu = c.model === "distant" ? cloth.eval_distant(back, c.xy[0], c.xy[1], c.radius, dirs)
      : c.model === "close-up" ? cloth.eval_close_up(back, c.xy[0], c.xy[1], dirs)
        : cloth.eval_blend(back, c.xy[0], c.xy[1], c.radius, dirs);
    let mean = 0;
    for (const v of cpu) mean += v / cpu.length;
    let num = 0, den = 0, within = 0, worst = 0;
    for (let i = 0; i < cpu.length; i++) {
      const d = Math.abs(gpu[i] - cpu[i]);
      num += d * d;
      den += cpu[i] * cpu[i];
      // Within 2 % of the value, or of a hundredth of the case's mean where the value is ~0.
      const rel = d / (Math.abs(cpu[i]) + 0.01 * mean);
      worst = Math.max(worst, rel);
      if (rel <= 0.02) within++;
    }
    return { ...c, values: cpu.length, rms: Math.sqrt(num / Math.max(den, 1e-30)), worst, within: within / cpu.length, mean };
  });
}

// In the page: draw the current state and summarise the pixels.
function frame() {
  const v = window.drawloom.view;
  const g = v.gl;
  const t0 = performance.now();
  v.render();
  const px = new Uint8Array(v.canvas.width * v.canvas.height * 4);
  g.readPixels(0, 0, v.canvas.width, v.canvas.height, g.RGBA, g.UNSIGNED_BYTE, px);
  const ms = performance.now() - t0;
  let sum = 0, sum2 = 0;
  const n = px.length / 4;
  for (let i = 0; i < px.length; i += 4) { const l = px[i] + px[i + 1] + px[i + 2]; sum += l; sum2 += l * l; }
  window.lastFrame = px;
  return { ms, mean: sum / n / 3, sd: Math.sqrt(Math.max(sum2 / n - (sum / n) ** 2, 0)) / 3 };
}

// In the page: the mean absolute difference (0–255) between this frame and the last.
function change(setup) {
  const v = window.drawloom.view;
  const before = window.lastFrame;
  Object.assign(v.state, setup);
  v.render();
  const g = v.gl;
  const px = new Uint8Array(v.canvas.width * v.canvas.height * 4);
  g.readPixels(0, 0, v.canvas.width, v.canvas.height, g.RGBA, g.UNSIGNED_BYTE, px);
  let d = 0;
  for (let i = 0; i < px.length; i++) if (i % 4 !== 3) d += Math.abs(px[i] - before[i]);
  window.lastFrame = px;
  return d / ((px.length / 4) * 3);
}

const VIEWS = {
  swatch: { mesh: "swatch", distance: 400, azimuth: 0.6, elevation: 0.9, back: false, backlight: false },
  garment: { mesh: "drape", distance: 4000, azimuth: 0.6, elevation: 0.5, back: false, backlight: false },
  drape: { mesh: "drape", distance: 1800, azimuth: 0.6, elevation: 0.5, back: false, backlight: false },
  threads: { mesh: "swatch", distance: 8, azimuth: 0.6, elevation: 0.9, back: false, backlight: false },
  back: { mesh: "swatch", distance: 60, azimuth: 0.6, elevation: 0.9, back: true, backlight: false },
  backlight: { mesh: "swatch", distance: 60, azimuth: 0.6, elevation: 0.9, back: false, backlight: true },
};

await withServedPage(drawloom, outDir, { width: 1320, height: 900 }, async (page, url, result) => {
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.drawloomReady >= 1, null, { timeout: 120000 });
  result.view_error = await page.evaluate(() => window.drawloom.viewError);
  await page.click("button[data-view=cloth-view]");
  result.agreement = { example: await page.evaluate(compare) };

  // Each view at 1280 × 720: its frame time, not blank, screenshotted.
  await page.evaluate(() => { const c = window.drawloom.view.canvas; c.width = 1280; c.height = 720; });
  result.views = {};
  for (const [name, state] of Object.entries(VIEWS)) {
    await page.evaluate((s) => Object.assign(window.drawloom.view.state, s), state);
    await page.evaluate(frame); // warm: the first frame of a view compiles nothing new, but pages in textures
    result.views[name] = await page.evaluate(frame);
    await page.locator("#cloth").screenshot({ path: join(outDir, `3d-${name}.png`) });
  }
  // What the controls change, on a smaller canvas.
  await page.evaluate(() => { const c = window.drawloom.view.canvas; c.width = 480; c.height = 300; });
  await page.evaluate((s) => Object.assign(window.drawloom.view.state, s, { sunAzimuth: 0.5 }), VIEWS.swatch);
  await page.evaluate(frame);
  result.changes = {
    light_turned: await page.evaluate(change, { sunAzimuth: 0.5 + Math.PI / 2 }),
    back: await page.evaluate(change, { back: true }),
    backlight: await page.evaluate(change, { back: false, backlight: true }),
  };

  // The path-traced still, in its worker: progressive, and not blank.
  await page.click("#render-still");
  await page.waitForFunction(() => window.drawloomStill.spp >= 2 || window.drawloomStill.error, null, { timeout: 300000 });
  const first = await page.evaluate(() => ({ ...window.drawloomStill }));
  await page.waitForFunction((n) => window.drawloomStill.spp >= n + 4 || window.drawloomStill.error, first.spp, { timeout: 300000 });
  const later = await page.evaluate(() => ({ ...window.drawloomStill }));
  await page.click("#stop-still");
  result.still = {
    first, later,
    ...(await page.evaluate(() => {
      const c = document.getElementById("still");
      const px = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
      let sum = 0, sum2 = 0;
      for (let i = 0; i < px.length; i += 4) { const l = px[i] + px[i + 1] + px[i + 2]; sum += l; sum2 += l * l; }
      const n = px.length / 4;
      return { width: c.width, height: c.height, sd: Math.sqrt(sum2 / n - (sum / n) ** 2) / 3 };
    })),
  };
  await page.locator("#still").screenshot({ path: join(outDir, "3d-still.png") });

  // The baked texture set, as a ZIP of PNGs.
  await page.fill("#bake-size", "64");
  const [download] = await Promise.all([page.waitForEvent("download", { timeout: 300000 }), page.click("#save-bake")]);
  const { readFile } = await import("node:fs/promises");
  const bytes = await readFile(await download.path());
  const names = [];
  for (let i = 0; i + 30 < bytes.length; i++) {
    if (bytes.readUInt32LE(i) === 0x04034b50) {
      const size = bytes.readUInt32LE(i + 18), len = bytes.readUInt16LE(i + 26);
      const name = bytes.subarray(i + 30, i + 30 + len).toString();
      const data = bytes.subarray(i + 30 + len, i + 30 + len + size);
      names.push({ name, png: data.subarray(1, 4).toString() === "PNG" });
      i += 29 + len + size;
    }
  }
  result.bake = { file: download.suggestedFilename(), maps: names };

  // An uneven sett through the file picker.
  const before = await page.evaluate(() => window.drawloomReady);
  await page.setInputFiles("#file", join(repo, "tests/fixtures/thick_thin.wif"));
  await page.waitForFunction((b) => window.drawloomReady > b, before);
  result.agreement.thick_thin = await page.evaluate(compare);
  result.page_errors = errors;
});
