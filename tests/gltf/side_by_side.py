#!/usr/bin/env python3
"""The bake beside drawloom's own render, in three.js in headless Chromium.

    python3 tests/gltf/side_by_side.py OUT_DIR [--drawloom target/release/drawloom]

For two drafts (the built-in snowflake twill, colourful; the white damask of the gallery's
self-design scene), it bakes the cloth onto a 3 m plane (`--mesh`, true scale), renders the same
plane, camera and light with drawloom at three distances (close: about 4 pixels a cell; mid: 1;
far: 8 cells a pixel), and runs compare.mjs, which renders the glTF in three.js and measures
both pictures. It writes OUT_DIR/results.json and every picture beside it, and prints a table.
"""
import json
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))

SIZE = 192          # pixels each way
FOV = 30.0          # vertical, degrees
TILT = 30.0         # the view's angle from the cloth's normal, degrees
PITCH_MM = 0.5      # 20 ends and picks a centimetre
PLANE_M = 3.0       # the plane's side
DRAFTS = {
    # name: (WIF, light direction towards the lamp, irradiance, sky radiance)
    "snowflake": ("scenes/snowflake.wif", [0.0, -0.5, 0.866], 2.0, 0.2),
    # Raking, 15° above the cloth along the warp, as the gallery's self-design scene.
    "damask": ("scenes/self-design.wif", [0.0, 0.966, 0.259], 3.0, 0.05),
}
# Cells a pixel: the pixel's footprint at the centre over the pitch.
DISTANCES = {"close": 0.25, "mid": 1.0, "far": 8.0}


def run(args):
    out = subprocess.run(args, cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"{' '.join(args)} failed:\n{out.stderr}")
    return out.stdout


def main():
    out_dir = os.path.abspath(sys.argv[1])
    drawloom = os.path.abspath(sys.argv[sys.argv.index("--drawloom") + 1]) if "--drawloom" in sys.argv \
        else os.path.join(ROOT, "target", "release", "drawloom")
    os.makedirs(out_dir, exist_ok=True)
    rel = os.path.abspath
    h = PLANE_M / 2
    plane = os.path.join(out_dir, "plane.obj")
    with open(plane, "w") as f:
        # The scene file's built-in plane: centred, in x–y, facing +z, u along x and v along y.
        f.write(f"v {-h} {-h} 0\nv {h} {-h} 0\nv {h} {h} 0\nv {-h} {h} 0\n"
                "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n")
    sett = ["--ends-per-cm", str(10 / PITCH_MM), "--picks-per-cm", str(10 / PITCH_MM)]
    views = []
    for name, (wif, light, irradiance, sky) in DRAFTS.items():
        bake_dir = os.path.join(out_dir, f"bake-{name}")
        theta = math.degrees(math.acos(light[2]))
        run([drawloom, "bake", wif, "-o", bake_dir, "--size", "512", "--mesh", plane,
             "--mm-per-uv", str(PLANE_M * 1000), "--light", f"{theta:.1f}"] + sett)
        stem = os.path.splitext(os.path.basename(wif))[0]
        info = json.loads(run([drawloom, "info", "--json", wif] + sett))
        rows = info["drawdown"]
        picks, ends = len(rows), len(rows[0])
        up = [[1 if ch == "#" else 0 for ch in r] for r in rows]
        # A cell's block: warp-faced or weft-faced where at least 70 % of the cells within
        # three of it show the warp or the weft; 0 (left out) at the blocks' borders.
        cls = []
        for j in range(picks):
            row = []
            for i in range(ends):
                s = [up[(j + dj) % picks][(i + di) % ends] for dj in range(-3, 4) for di in range(-3, 4)]
                f = sum(s) / len(s)
                row.append(1 if f >= 0.7 else -1 if f <= 0.3 else 0)
            cls.append(row)
        for dist, cells_per_px in DISTANCES.items():
            px_m = cells_per_px * PITCH_MM / 1000
            d = px_m * SIZE / (2 * math.tan(math.radians(FOV / 2)))
            t = math.radians(TILT)
            cam = {"position": [0.0, -d * math.sin(t), d * math.cos(t)], "look_at": [0.0, 0.0, 0.0],
                   "up": [0.0, 1.0, 0.0], "fov": FOV}
            scene = os.path.join(out_dir, f"{name}-{dist}.toml")
            with open(scene, "w") as f:
                f.write(f"""[render]
width = {SIZE}
height = {SIZE}
spp = 32
max_depth = 3

[camera]
position = {cam['position']}
look_at = {cam['look_at']}
up = {cam['up']}
fov = {FOV}

[background]
radiance = {sky}

[[light]]
type = "directional"
direction = {light}
irradiance = {irradiance}

[[material]]
type = "cloth"
name = "cloth"
wif = "{os.path.join(ROOT, wif)}"
mm_per_uv = {PLANE_M * 1000}
sett = {{ ends_per_cm = {10 / PITCH_MM}, picks_per_cm = {10 / PITCH_MM} }}

[[object]]
shape = "plane"
material = "cloth"
width = {PLANE_M}
height = {PLANE_M}
""")
            png = os.path.join(out_dir, f"{name}-{dist}-drawloom.png")
            run([drawloom, "render", scene, "-o", png, "--tonemap", "clamp"])
            view = {"name": f"{name} {dist}", "gltf": rel(os.path.join(bake_dir, f"{stem}.gltf")),
                    "drawloom_png": rel(png), "out_png": rel(os.path.join(out_dir, f"{name}-{dist}-three.png")),
                    "width": SIZE, "height": SIZE, "camera": cam,
                    "light": {"direction": light, "irradiance": irradiance}, "sky": sky}
            view["cells"] = {"origin": [-h, -h], "pitch_mm": [PITCH_MM, PITCH_MM], "ends": ends,
                             "picks": picks}
            if name == "damask":
                view["cells"]["class"] = cls
            views.append(view)
    config = os.path.join(out_dir, "views.json")
    with open(config, "w") as f:
        json.dump({"views": views}, f)
    out = run(["node", os.path.join(HERE, "compare.mjs"), config])
    results = [json.loads(l) for l in out.splitlines() if l.startswith("{")]
    with open(os.path.join(out_dir, "results.json"), "w") as f:
        json.dump(results, f, indent=1)
    print(f"{'view':<16} {'ΔE':>6} {'r 4×4':>6} {'r cells':>8} {'C three':>8} {'C drawloom':>11}")
    for r in results:
        c3 = f"{r['contrast_three']:.3f}" if "contrast_three" in r else ""
        cd = f"{r['contrast_drawloom']:.3f}" if "contrast_drawloom" in r else ""
        rc = f"{r['cell_correlation']:.3f}" if "cell_correlation" in r else ""
        print(f"{r['name']:<16} {r['delta_e']:6.2f} {r['correlation']:6.3f} {rc:>8} {c3:>8} {cd:>11}")


if __name__ == "__main__":
    main()
