// The page: open a draft (built-in, dropped, picked, or the one `drawloom serve FILE` gives),
// show the reader's warnings and errors with their lines, the draft as `drawloom draft` draws
// it, the fabric at true scale with a sett control, and the cloth in 3-D, lit and turning, with
// drawloom's own model in its shaders (view3d.js, cloth.glsl).
import init, { WebCloth, WebDraft } from "./pkg/drawloom_web.js";
import { ClothView } from "./view3d.js";
import { zip } from "./zip.js";

const $ = (id) => document.getElementById(id);
let draft = null;
// The opened draft's text and name (null for the built-in one), and the sett the user set (0:
// the draft's own), for the still's worker, which reads the draft again.
let opened = { text: null, name: "" };
let settOverride = [0, 0];

function messages(errors, warnings) {
  const box = $("messages");
  box.replaceChildren();
  for (const [kind, list] of [["error", errors], ["warning", warnings]]) {
    for (const text of list) {
      const p = document.createElement("div");
      p.className = kind;
      p.textContent = `${kind}: ${text}`;
      box.append(p);
    }
  }
}

function showDraft() {
  $("draft-svg").innerHTML = draft.draft_svg($("draft-back").checked);
}

function showFabric() {
  const canvas = $("fabric");
  const areaMm = Math.max(10, Number($("area-cm").value || 10) * 10);
  const mmPerPx = areaMm / canvas.width;
  const rgba = draft.fabric_rgba(canvas.width, canvas.height, mmPerPx, $("fabric-back").checked);
  canvas.getContext("2d").putImageData(new ImageData(new Uint8ClampedArray(rgba), canvas.width, canvas.height), 0, 0);
  $("sett").textContent = `${draft.sett_text()} · ${(areaMm / 10).toFixed(1)} cm across`;
  window.drawloomFabric = { mmPerPx, back: $("fabric-back").checked };
}

// ---- the 3-D view ----
let view = null;
let viewError = null;
let frameRequested = false;

function redraw() {
  if (!view || frameRequested) return;
  frameRequested = true;
  requestAnimationFrame(() => {
    frameRequested = false;
    view.render();
  });
}

function showCloth() {
  if (!view) return;
  try {
    view.setCloth(new WebCloth(draft));
    viewError = null;
    $("cloth-info").textContent = `${draft.sett_text()} · repeat ${draft.repeat_mm().map((v) => v.toFixed(1)).join(" × ")} mm`;
  } catch (e) {
    viewError = String(e.message ?? e);
    $("cloth-info").textContent = viewError;
  }
  redraw();
}

function controls() {
  const s = view.state;
  if (s.mesh !== $("mesh").value) s.distance = $("mesh").value === "drape" ? 1800 : 400;
  s.mesh = $("mesh").value;
  s.sunAzimuth = (Number($("sun-azimuth").value) * Math.PI) / 180;
  s.sunElevation = (Number($("sun-elevation").value) * Math.PI) / 180;
  s.back = $("cloth-back").checked;
  s.backlight = $("backlight").checked;
  s.exposure = 2 ** Number($("exposure").value);
  redraw();
}

function open(next) {
  draft = next;
  $("title").textContent = draft.title();
  const m = /([\d.]+) epi × ([\d.]+) ppi/.exec(draft.sett_text());
  if (m) { $("epi").value = m[1]; $("ppi").value = m[2]; }
  messages([], draft.warnings());
  showDraft();
  showFabric();
  showCloth();
  window.drawloomReady = (window.drawloomReady ?? 0) + 1;
}

function openText(text, name) {
  try {
    const next = new WebDraft(text, name);
    opened = { text, name };
    settOverride = [0, 0];
    open(next);
  } catch (e) {
    messages([String(e.message ?? e)], []);
    window.drawloomReady = (window.drawloomReady ?? 0) + 1;
  }
}

async function openFile(file) {
  // WIF is ASCII, and real files carry Latin-1 or Windows-1252: read the bytes as 1252.
  const bytes = new Uint8Array(await file.arrayBuffer());
  openText(new TextDecoder("windows-1252").decode(bytes), file.name);
}

await init();
for (const b of document.querySelectorAll(".tabs button")) {
  b.addEventListener("click", () => {
    for (const o of document.querySelectorAll(".tabs button")) o.classList.toggle("on", o === b);
    for (const v of document.querySelectorAll(".view")) v.classList.toggle("on", v.id === b.dataset.view);
  });
}
$("file").addEventListener("change", (e) => e.target.files[0] && openFile(e.target.files[0]));
const drop = $("drop");
drop.addEventListener("dragover", (e) => { e.preventDefault(); drop.classList.add("over"); });
drop.addEventListener("dragleave", () => drop.classList.remove("over"));
drop.addEventListener("drop", (e) => {
  e.preventDefault();
  drop.classList.remove("over");
  if (e.dataTransfer.files[0]) openFile(e.dataTransfer.files[0]);
});
$("draft-back").addEventListener("change", showDraft);
for (const id of ["area-cm", "fabric-back"]) $(id).addEventListener("change", showFabric);
for (const id of ["epi", "ppi"]) {
  $(id).addEventListener("change", () => {
    settOverride = [Number($("epi").value) || 0, Number($("ppi").value) || 0];
    draft.set_sett(...settOverride);
    showFabric();
    showCloth();
  });
}
// Export: the draft as SVG or PNG, the fabric as PNG, named after the draft.
function download(blob, name) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}
const stem = () => draft.title().replace(/[^\w.-]+/g, "_").replace(/\.wif$/i, "");
$("save-draft-svg").addEventListener("click", () =>
  download(new Blob([draft.draft_svg($("draft-back").checked)], { type: "image/svg+xml" }), `${stem()}-draft.svg`));
$("save-draft-png").addEventListener("click", async () => {
  const svg = draft.draft_svg($("draft-back").checked);
  const img = new Image();
  img.src = URL.createObjectURL(new Blob([svg], { type: "image/svg+xml" }));
  await img.decode();
  const c = document.createElement("canvas");
  [c.width, c.height] = [img.naturalWidth, img.naturalHeight];
  c.getContext("2d").drawImage(img, 0, 0);
  c.toBlob((b) => download(b, `${stem()}-draft.png`), "image/png");
});
$("save-fabric").addEventListener("click", () =>
  $("fabric").toBlob((b) => download(b, `${stem()}-fabric.png`), "image/png"));

// The path-traced still, in a worker.
const worker = new Worker("render-worker.js", { type: "module" });
let stillId = 0;
window.drawloomStill = { spp: 0, noise: null, error: null };
worker.onmessage = (e) => {
  const m = e.data;
  if (m.id !== stillId) return;
  if (m.type === "error") {
    $("still-info").textContent = `the still failed: ${m.message}`;
    window.drawloomStill.error = m.message;
    return;
  }
  const c = $("still");
  [c.width, c.height] = [m.width, m.height];
  c.getContext("2d").putImageData(new ImageData(new Uint8ClampedArray(m.rgba), m.width, m.height), 0, 0);
  $("still-info").textContent = `${m.spp} samples a pixel · noise ${(100 * m.noise).toFixed(1)} % · ${m.seconds.toFixed(1)} s`;
  Object.assign(window.drawloomStill, { spp: m.spp, noise: m.noise, seconds: m.seconds });
};
$("render-still").addEventListener("click", () => {
  if (!view) return;
  stillId++;
  window.drawloomStill = { spp: 0, noise: null, error: null };
  const c = $("cloth");
  const req = view.stillRequest(c.width / 2, c.height / 2);
  worker.postMessage({ type: "start", id: stillId, text: opened.text, name: opened.name, sett: settOverride, maxSpp: 1024, ...req });
  $("still-info").textContent = "rendering…";
});
$("stop-still").addEventListener("click", () => { stillId++; worker.postMessage({ type: "stop", id: stillId }); });
$("save-still").addEventListener("click", () =>
  $("still").toBlob((b) => download(b, `${stem()}-still.png`), "image/png"));

// The baked texture set of one repeat, both faces, as PNGs in one ZIP.
$("save-bake").addEventListener("click", async () => {
  $("cloth-info").textContent = "baking…";
  await new Promise((r) => setTimeout(r, 0));
  const bake = new WebCloth(draft).bake(Number($("bake-size").value) || 512);
  const c = document.createElement("canvas");
  [c.width, c.height] = [bake.width(), bake.height()];
  const files = [];
  for (let k = 0; k < bake.count(); k++) {
    const px = new Uint8ClampedArray(bake.rgba(k));
    c.getContext("2d").putImageData(new ImageData(px, c.width, c.height), 0, 0);
    const blob = await new Promise((r) => c.toBlob(r, "image/png"));
    files.push({ name: `${stem()}-${bake.name(k)}.png`, bytes: new Uint8Array(await blob.arrayBuffer()) });
  }
  bake.free();
  download(zip(files), `${stem()}-textures.zip`);
  $("cloth-info").textContent = `baked ${files.length} maps of ${c.width} × ${c.height}`;
});

$("save-cloth").addEventListener("click", () => {
  view.render();
  $("cloth").toBlob((b) => download(b, `${stem()}-3d.png`), "image/png");
});

try {
  const glsl = await fetch("cloth.glsl").then((r) => r.text());
  view = new ClothView($("cloth"), glsl);
} catch (e) {
  viewError = String(e.message ?? e);
  $("cloth-info").textContent = `3-D view unavailable: ${viewError}`;
}
if (view) {
  for (const id of ["mesh", "sun-azimuth", "sun-elevation", "cloth-back", "backlight", "exposure"]) {
    $(id).addEventListener("input", controls);
  }
  const canvas = $("cloth");
  let drag = null;
  canvas.addEventListener("pointerdown", (e) => { drag = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener("pointerup", () => { drag = null; });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    const s = view.state;
    s.azimuth -= (e.clientX - drag[0]) * 0.01;
    s.elevation = Math.min(1.55, Math.max(-1.55, s.elevation + (e.clientY - drag[1]) * 0.01));
    drag = [e.clientX, e.clientY];
    redraw();
  });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    view.state.distance = Math.min(8000, Math.max(2, view.state.distance * Math.exp(e.deltaY * 0.001)));
    redraw();
  }, { passive: false });
  $("zoom-far").addEventListener("click", () => { view.state.distance = view.state.mesh === "drape" ? 4000 : 1200; redraw(); });
  $("zoom-near").addEventListener("click", () => { view.state.distance = 8; redraw(); });
  for (const b of document.querySelectorAll(".tabs button")) b.addEventListener("click", redraw);
  controls();
}

const given = await fetch("initial.wif").then((r) => (r.ok ? r.arrayBuffer() : null)).catch(() => null);
if (given) {
  openText(new TextDecoder("windows-1252").decode(new Uint8Array(given)), "initial.wif");
} else {
  open(WebDraft.example());
}
window.drawloom = { get draft() { return draft; }, get view() { return view; }, get viewError() { return viewError; }, WebCloth };
