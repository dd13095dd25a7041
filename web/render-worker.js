// The path-traced still, in a Web Worker so that the page stays live: drawloom's own path
// tracer (WebStill), one sample per pixel a pass, each pass posted back as it lands, until the
// page says stop or the still reaches its samples.
import init, { WebDraft, WebStill } from "./pkg/drawloom_web.js";

const ready = init();
let current = 0;

self.onmessage = async (e) => {
  const m = e.data;
  current = m.id; // a new start, or a stop, ends the run before it
  if (m.type !== "start") return;
  await ready;
  let still;
  try {
    const draft = m.text === null ? WebDraft.example() : new WebDraft(m.text, m.name);
    if (m.sett[0] > 0 || m.sett[1] > 0) draft.set_sett(m.sett[0], m.sett[1]);
    still = new WebStill(draft, m.mesh.pos, m.mesh.nor, m.mesh.uv, m.mesh.idx, m.mesh.size,
      m.eye, m.target, m.fovDeg, m.width, m.height, m.light);
  } catch (err) {
    self.postMessage({ type: "error", id: m.id, message: String(err.message ?? err) });
    return;
  }
  const t0 = performance.now();
  while (current === m.id) {
    const spp = still.pass();
    const rgba = still.rgba(m.exposure);
    self.postMessage({ type: "pass", id: m.id, spp, noise: still.noise(), seconds: (performance.now() - t0) / 1000,
      width: m.width, height: m.height, rgba }, [rgba.buffer]);
    if (spp >= m.maxSpp) break;
    // Let a stop or a new start arrive between passes.
    await new Promise((r) => setTimeout(r, 0));
  }
  still.free();
};
