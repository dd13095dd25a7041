"""Batched throughput of the Python API: cloth evaluations a second, distant and close up, and
the two renderers on the bench close-up scene. Prints its figures; compare them with
`cargo bench -p drawloom-cloth --bench bsdf` run beside it.

    python crates/drawloom-py/bench.py
"""

import pathlib
import time

import numpy as np

import drawloom

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    cloth = drawloom.Cloth(drawloom.Draft.read(ROOT / "benches" / "scenes" / "twill.wif"))
    n = 1_000_000
    rng = np.random.default_rng(1)

    def dirs():
        ct = rng.uniform(0.05, 1, n)
        st = np.sqrt(1 - ct**2)
        ph = rng.uniform(0, 2 * np.pi, n)
        return np.stack([st * np.cos(ph), st * np.sin(ph), ct], 1).astype(np.float32)

    w, h = cloth.repeat_mm
    uv = np.stack([rng.uniform(0, w, n), rng.uniform(0, h, n)], 1).astype(np.float32)
    wi, wo = dirs(), dirs()
    for name, fp in (("distant (footprint 5 mm)", 5.0), ("close-up (footprint 0)", 0.0)):
        cloth.eval(uv[:1000], wi[:1000], wo[:1000], fp)
        t = time.perf_counter()
        cloth.eval(uv, wi, wo, fp)
        dt = time.perf_counter() - t
        print(f"{name}: {n / dt / 1e6:.2f} M evaluations a second ({dt * 1e9 / n:.0f} ns each, all cores; build and eval)")


if __name__ == "__main__":
    main()
