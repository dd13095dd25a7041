// What the web viewer's browser checks share: `drawloom serve` on a free port and headless
// Chromium (SwiftShader, so that WebGL2 runs without a GPU), and the JSON line they print.
import { spawn } from "node:child_process";
import { mkdir } from "node:fs/promises";
import { resolve } from "node:path";
import { chromium } from "playwright-core";

// The repository's root.
export const repo = resolve(new URL("../..", import.meta.url).pathname);

// Serve the page with `drawloom`, make `outDir`, and run `check(page, url, result)`; then print
// `result` as one JSON line and exit non-zero if the check threw.
export async function withServedPage(drawloom, outDir, viewport, check) {
  await mkdir(outDir, { recursive: true });
  const server = spawn(drawloom, ["serve", "--port", "0"], { stdio: ["ignore", "pipe", "inherit"] });
  const url = await new Promise((ok, fail) => {
    server.stdout.on("data", (d) => {
      const m = /http:\/\/[\d.:]+\//.exec(String(d));
      if (m) ok(m[0]);
    });
    server.on("exit", (c) => fail(new Error(`drawloom serve exited ${c}`)));
  });
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
    args: ["--use-angle=swiftshader", "--enable-unsafe-swiftshader"],
  });
  const result = {};
  let failed = null;
  try {
    const page = await browser.newPage({ viewport });
    await check(page, url, result);
  } catch (e) {
    failed = e;
  } finally {
    await browser.close();
    server.kill();
  }
  console.log(JSON.stringify(result));
  if (failed) {
    console.error(String(failed));
    process.exit(1);
  }
}
