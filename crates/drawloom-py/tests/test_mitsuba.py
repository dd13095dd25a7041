"""Two renderers, one image: Mitsuba 3 with the `drawloom_cloth` BSDF against drawloom's own
path tracer, same scene, camera, light, samples and depth.

Skipped where `mitsuba` is not installed (`pip install mitsuba`; its llvm variant needs
Debian's libllvm19); CI installs both.
"""

import pathlib

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba")
dr = pytest.importorskip("drjit")

import drawloom  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[3]
W, H, SPP = 128, 96, 64


def variant():
    for v in ("llvm_ad_rgb", "scalar_rgb"):
        if v in mi.variants():
            try:
                mi.set_variant(v)
                return v
            except Exception:  # an llvm variant without libLLVM
                continue
    pytest.skip("no usable Mitsuba variant")


def render_both(wif, mm_per_uv, camera, light, sky, plane_rotate_x):
    import drawloom.mitsuba

    drawloom.mitsuba.register()
    to_world = mi.ScalarTransform4f().rotate([1, 0, 0], plane_rotate_x)
    emitter = {"type": "point", "position": light["position"], "intensity": {"type": "rgb", "value": light["intensity"]}}
    scene = mi.load_dict({
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 3},
        "sensor": {
            "type": "perspective", "fov": camera["fov"], "fov_axis": camera.get("fov_axis", "y"),
            "to_world": mi.ScalarTransform4f().look_at(origin=camera["position"], target=camera["look_at"], up=camera["up"]),
            "film": {"type": "hdrfilm", "width": W, "height": H, "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": SPP},
        },
        "light": emitter,
        "env": {"type": "constant", "radiance": {"type": "rgb", "value": sky}},
        "cloth": {"type": "rectangle", "to_world": to_world,
                  "bsdf": {"type": "drawloom_cloth", "filename": str(wif), "mm_per_uv": mm_per_uv}},
    })
    ours = drawloom.render({
        "render": {"width": W, "height": H, "spp": SPP, "max_depth": 3},
        "camera": camera,
        "background": {"radiance": sky},
        "light": [{"type": "point", **light}],
        "material": [{"type": "cloth", "name": "c", "wif": str(wif), "mm_per_uv": mm_per_uv}],
        "object": [{"shape": "plane", "material": "c", "width": 2.0, "height": 2.0, "rotate": [plane_rotate_x, 0, 0]}],
    })
    theirs = np.array(mi.render(scene, spp=SPP))[:, :, :3]
    return theirs, ours


def compare(theirs, ours):
    b = 16
    blocks = lambda a: a.reshape(H // b, b, W // b, b, 3).mean(axis=(1, 3))
    mean_ratio = theirs.mean() / ours.mean()
    rmse = np.sqrt(((blocks(theirs) - blocks(ours)) ** 2).mean()) / ours.mean()
    return mean_ratio, rmse


def test_the_bench_close_up_in_mitsuba_matches_drawloom():
    """benches/scenes/quality/closeup.toml: a 2/2 twill tilted 35° from the camera, a point
    light and a constant sky."""
    v = variant()
    wif = ROOT / "benches" / "scenes" / "twill.wif"
    repeat = drawloom.Cloth(drawloom.Draft.read(wif)).repeat_mm[0]
    camera = {"position": [0.0, 1.6, 1.12], "look_at": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0], "fov": 40, "fov_axis": "x"}
    light = {"position": [0.9, 2.2, 1.6], "intensity": 7.0}
    theirs, ours = render_both(wif, 40 * repeat, camera, light, 0.25, -90)
    mean_ratio, rmse = compare(theirs, ours)
    print(f"{v}: close-up mean ratio {mean_ratio:.4f}, 16×16 block RMSE {100 * rmse:.2f} % of the mean")
    assert abs(mean_ratio - 1) <= 0.02
    assert rmse <= 0.03


def test_light_through_the_gaps_in_mitsuba_matches_drawloom():
    """The gallery's open weave (threads half their spacing), a lamp behind it and a sky: what
    the camera sees is light through the threads and the sky through the gaps."""
    v = variant()
    wif = ROOT / "scenes" / "gaps.wif"
    camera = {"position": [0.0, -0.4, 1.4], "look_at": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0], "fov": 20}
    light = {"position": [0.3, 0.4, -1.5], "intensity": 6.0}
    theirs, ours = render_both(wif, 40.0, camera, light, 0.1, 0)
    mean_ratio, rmse = compare(theirs, ours)
    print(f"{v}: gaps mean ratio {mean_ratio:.4f}, 16×16 block RMSE {100 * rmse:.2f} % of the mean")
    assert abs(mean_ratio - 1) <= 0.02
    assert rmse <= 0.03


def test_the_bsdf_loads_from_xml_and_evaluates_like_the_batched_call():
    variant()
    import drawloom.mitsuba

    drawloom.mitsuba.register()
    wif = ROOT / "tests" / "fixtures" / "twill22.wif"
    bsdf = mi.load_string(
        f"""<bsdf version="3.0.0" type="drawloom_cloth">
              <string name="filename" value="{wif}"/>
              <float name="mm_per_uv" value="10"/>
              <string name="warp" value="silk"/>
            </bsdf>"""
    )
    si = dr.zeros(mi.SurfaceInteraction3f)
    si.uv = mi.Point2f(0.03, 0.07)
    # Mitsuba's frame (s, t, n): the viewer at 40° in the (t, n) plane, the light opposite.
    si.wi = mi.Vector3f(0.0, 0.6428, 0.7660)
    wo = mi.Vector3f(0.0, -0.6428, 0.7660)
    value = np.array(bsdf.eval(mi.BSDFContext(), si, wo)).reshape(-1)[:3]
    cloth = drawloom.Cloth(drawloom.Draft.read(wif), warp="silk")
    # drawloom's (x, y, z) is Mitsuba's (t, s, n); its eval has no cosine.
    want = cloth.eval(
        np.float32([[0.3, 0.7]]), np.float32([[-0.6428, 0.0, 0.7660]]), np.float32([[0.6428, 0.0, 0.7660]])
    )[0] * 0.7660
    assert np.allclose(value, want, rtol=1e-4, atol=1e-6), (value, want)
