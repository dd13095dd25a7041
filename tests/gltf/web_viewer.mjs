// The web viewer in headless Chromium: `node web_viewer.mjs DRAWLOOM OUT_DIR`.
//
// Starts `drawloom serve` on a free port, opens the page, and checks, printing one JSON line:
//  - the built-in draft's draft view (an SVG with its numbers) and fabric view (a canvas that
//    is not blank);
//  - a fixture draft opened through the file picker: its title, and the fabric view's colours,
//    averaged cell by cell, against the drawdown's thread colours (Pearson's r ≥ 0.9);
//  - the sett control: a new ends-per-inch changes the fabric;
//  - a broken WIF: its error on the page, with the file and the line.
// Screenshots of each view go to OUT_DIR.
import { join } from "node:path";
import { repo, withServedPage } from "./served.mjs";

const [drawloom, outDir] = process.argv.slice(2);
await withServedPage(drawloom, outDir, { width: 1200, height: 900 }, async (page, url, result) => {
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.drawloomReady >= 1, null, { timeout: 60000 });
  result.title = await page.textContent("#title");
  result.draft_numbers = await page.evaluate(() =>
    [...document.querySelectorAll("#draft-svg text")].filter((t) => /^\d+$/.test(t.textContent)).length);
  await page.screenshot({ path: join(outDir, "draft.png"), fullPage: true });
  await page.click("button[data-view=fabric-view]");
  await page.screenshot({ path: join(outDir, "fabric.png") });
  const fabricStats = () => page.evaluate(() => {
    const c = document.getElementById("fabric");
    const px = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let sum = 0, sum2 = 0;
    for (let i = 0; i < px.length; i += 4) { const l = px[i] + px[i + 1] + px[i + 2]; sum += l; sum2 += l * l; }
    const n = px.length / 4;
    return { mean: sum / n, sd: Math.sqrt(sum2 / n - (sum / n) ** 2), hash: px.reduce((h, v, i) => (h * 31 + v * (i % 97 + 1)) % 1000000007, 7) };
  });
  result.fabric = await fabricStats();

  // A fixture through the file picker.
  const before = await page.evaluate(() => window.drawloomReady);
  await page.setInputFiles("#file", join(repo, "tests/fixtures/thick_thin.wif"));
  await page.waitForFunction((b) => window.drawloomReady > b, before);
  result.opened_title = await page.textContent("#title");
  result.correlation = await page.evaluate(() => {
    const d = window.drawloom.draft;
    const c = document.getElementById("fabric");
    const px = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    const { mmPerPx } = window.drawloomFabric;
    const xe = d.warp_edges_mm(), ye = d.weft_edges_mm();
    const [w, h] = [xe[xe.length - 1], ye[ye.length - 1]];
    const want = d.drawdown_colors(false);
    const find = (edges, v) => { let k = 0; while (k + 2 < edges.length && edges[k + 1] <= v) k++; return k; };
    const cells = new Map();
    for (let y = 0; y < c.height; y++) {
      for (let x = 0; x < c.width; x++) {
        const fx = ((x + 0.5) * mmPerPx) % w, fy = ((y + 0.5) * mmPerPx) % h;
        const i = find(xe, fx), j = find(ye, fy);
        const key = j * d.ends() + i;
        const cell = cells.get(key) ?? [0, 0, 0, 0];
        const o = 4 * (y * c.width + x);
        cell[0] += px[o]; cell[1] += px[o + 1]; cell[2] += px[o + 2]; cell[3] += 1;
        cells.set(key, cell);
      }
    }
    const a = [], b = [];
    for (const [key, cell] of cells) {
      for (let k = 0; k < 3; k++) { a.push(cell[k] / cell[3]); b.push(want[3 * key + k]); }
    }
    const mean = (v) => v.reduce((s, x) => s + x, 0) / v.length;
    const [ma, mb] = [mean(a), mean(b)];
    let sab = 0, saa = 0, sbb = 0;
    for (let k = 0; k < a.length; k++) { sab += (a[k] - ma) * (b[k] - mb); saa += (a[k] - ma) ** 2; sbb += (b[k] - mb) ** 2; }
    return sab / Math.sqrt(saa * sbb);
  });
  await page.screenshot({ path: join(outDir, "fabric-thick-thin.png") });

  // The sett control.
  const beforeSett = await fabricStats();
  await page.fill("#epi", "8");
  await page.dispatchEvent("#epi", "change");
  result.sett_changes_fabric = (await fabricStats()).hash !== beforeSett.hash;
  result.sett_text = await page.textContent("#sett");

  // Export: the fabric as a PNG download.
  await page.click("button[data-view=fabric-view]");
  const [download] = await Promise.all([page.waitForEvent("download"), page.click("#save-fabric")]);
  result.export_name = download.suggestedFilename();
  const saved = await download.path();
  const { readFile } = await import("node:fs/promises");
  result.export_png = (await readFile(saved)).subarray(1, 4).toString() === "PNG";

  // A broken WIF.
  const b2 = await page.evaluate(() => window.drawloomReady);
  await page.setInputFiles("#file", join(repo, "tests/fixtures/bad/not_a_number.wif"));
  await page.waitForFunction((b) => window.drawloomReady > b, b2);
  result.error = await page.textContent("#messages .error");
  await page.screenshot({ path: join(outDir, "error.png") });
  result.page_errors = errors;
});
