// The page: open a draft (built-in, dropped, picked, or the one `drawloom serve FILE` gives),
// show the reader's warnings and errors with their lines, the draft as `drawloom draft` draws
// it, and the fabric at true scale with a sett control.
import init, { WebDraft } from "./pkg/drawloom_web.js";

const $ = (id) => document.getElementById(id);
let draft = null;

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

function open(next) {
  draft = next;
  $("title").textContent = draft.title();
  const m = /([\d.]+) epi × ([\d.]+) ppi/.exec(draft.sett_text());
  if (m) { $("epi").value = m[1]; $("ppi").value = m[2]; }
  messages([], draft.warnings());
  showDraft();
  showFabric();
  window.drawloomReady = (window.drawloomReady ?? 0) + 1;
}

function openText(text, name) {
  try {
    open(new WebDraft(text, name));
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
    draft.set_sett(Number($("epi").value) || 0, Number($("ppi").value) || 0);
    showFabric();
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

const given = await fetch("initial.wif").then((r) => (r.ok ? r.arrayBuffer() : null)).catch(() => null);
if (given) {
  openText(new TextDecoder("windows-1252").decode(new Uint8Array(given)), "initial.wif");
} else {
  open(WebDraft.example());
}
window.drawloom = { get draft() { return draft; } };
