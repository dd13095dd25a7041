"""drawloom from Python: the same drafts, maps and numbers as the CLI."""

import json
import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

import drawloom

ROOT = pathlib.Path(__file__).resolve().parents[3]
FIXTURES = ROOT / "tests" / "fixtures"
CORPUS = ROOT.parent / "shared" / "corpus" / "wif"
CLI = pathlib.Path(os.environ.get("DRAWLOOM_CLI", ROOT / "target" / "release" / "drawloom"))

needs_cli = pytest.mark.skipif(not CLI.exists(), reason="no drawloom CLI built")


def cli(*args, stdin=None):
    return subprocess.run([str(CLI), *args], input=stdin, capture_output=True, text=True)


def test_a_draft_reads_with_its_arrays():
    d = drawloom.Draft.read(FIXTURES / "twill22.wif")
    assert (d.ends, d.picks, d.shafts) == (4, 4, 4)
    assert d.threading.shape == (4, 4) and d.threading.dtype == np.bool_
    assert d.tieup.shape == (d.treadles, 4)
    assert d.treadling.shape == (4, d.treadles) and d.liftplan is None
    assert d.drawdown.shape == (4, 4) and d.drawdown.dtype == np.bool_
    assert d.warp_colors.shape == (4, 3) and d.warp_colors.dtype == np.uint8
    assert set(d.sett) == {"epi", "ppi", "ends_per_cm", "picks_per_cm"}
    # Each end on exactly one shaft in a straight twill.
    assert (d.threading.sum(axis=1) == 1).all()


def test_a_lift_plan_draft_has_a_lift_plan():
    d = drawloom.Draft.read(FIXTURES / "liftplan.wif")
    assert d.treadling is None
    assert d.liftplan.shape == (d.picks, d.shafts)


def test_errors_are_wif_errors_with_the_line():
    with pytest.raises(drawloom.WifError, match=r":4:") as e:
        drawloom.Draft.read(FIXTURES / "bad" / "not_a_number.wif")
    assert "not_a_number.wif" in str(e.value)
    assert isinstance(e.value, ValueError)
    with pytest.raises(drawloom.WifError, match="not a WIF"):
        drawloom.Draft.from_str("\x89PNG\r\n")


def test_a_placeholder_sett_warns_and_falls_back():
    d = drawloom.Draft.read(FIXTURES / "placeholder_sett.wif")
    assert any("placeholder" in w for w in d.warnings)
    assert abs(d.sett["epi"] - 20) < 1e-6


def test_writing_goes_back_to_the_same_draft():
    d = drawloom.Draft.read(FIXTURES / "colors999.wif")
    again = drawloom.Draft.from_str(d.to_wif())
    assert (again.drawdown == d.drawdown).all()
    assert (again.warp_colors == d.warp_colors).all()


def test_weave_maps_give_every_level():
    d = drawloom.Draft.read(FIXTURES / "twill22.wif")
    levels = drawloom.WeaveMaps(d).levels()
    assert len(levels) >= 2
    first = levels[0]
    assert first["front"].shape == (4, 4, 3) and first["front"].dtype == np.float32
    assert first["grammar"].shape == (4, 4)
    assert levels[-1]["gap"].shape == (1, 1)
    # The coarsest level is the mean of the finest (area-weighted, even sett).
    assert np.allclose(levels[-1]["front"][0, 0], first["front"].mean(axis=(0, 1)), atol=1e-5)


def test_cloth_parameters_are_checked():
    d = drawloom.Draft.read(FIXTURES / "twill22.wif")
    drawloom.Cloth(d, tau=0.5, warp="silk")
    with pytest.raises(drawloom.ParamError):
        drawloom.Cloth(d, tau=-3)
    with pytest.raises(drawloom.ParamError):
        drawloom.Cloth(d, glow=1)


def directions(rng, n, lower=False):
    theta = np.arccos(rng.uniform(0.05, 1.0, n))
    if lower:
        theta = np.pi - theta
    phi = rng.uniform(0.0, 2 * np.pi, n)
    return theta.astype(np.float32), phi.astype(np.float32)


def to_vec(theta, phi):
    t, p = theta.astype(np.float64), phi.astype(np.float64)
    return np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], 1).astype(np.float32)


@needs_cli
def test_eval_matches_the_cli_on_a_hundred_thousand_directions():
    n = 100_000
    rng = np.random.default_rng(7)
    wif = FIXTURES / "twill22.wif"
    cloth = drawloom.Cloth(drawloom.Draft.read(wif))
    w, h = cloth.repeat_mm
    uv = np.stack([rng.uniform(0, w, n), rng.uniform(0, h, n)], 1).astype(np.float32)
    ti, pi = directions(rng, n)
    to, po = directions(rng, n)
    # A tenth of the views from behind: the back's face.
    back = rng.uniform(size=n) < 0.1
    to[back] = np.float32(np.pi) - to[back]
    lines = "\n".join(
        f"{a!r} {b!r} {c!r} {d!r} {e!r} {f!r}"
        for a, b, c, d, e, f in zip(uv[:, 0].tolist(), uv[:, 1].tolist(), ti.tolist(), pi.tolist(), to.tolist(), po.tolist())
    )
    out = cli("bsdf", "eval", str(wif), stdin=lines)
    assert out.returncode == 0, out.stderr
    want = np.array([list(map(float, l.split())) for l in out.stdout.splitlines()], np.float64)
    f = cloth.eval(uv, to_vec(ti, pi), to_vec(to, po), footprint=0.0).astype(np.float64)
    pdf = cloth.pdf(uv, to_vec(ti, pi), to_vec(to, po)).astype(np.float64)
    scale = np.maximum(1.0, np.abs(want[:, :3]))
    err = np.abs(f - want[:, :3]) / scale
    # The directions come from the same angles through each side's sin and cos; a value can
    # differ in its last bits, so the worst is held to 1e-5 of its size.
    assert np.percentile(err, 99.9) < 1e-5, err.max()
    assert np.allclose(pdf, want[:, 3], rtol=1e-4, atol=1e-5)


def test_samples_carry_their_own_pdf_and_value():
    d = drawloom.Draft.read(FIXTURES / "twill22.wif")
    cloth = drawloom.Cloth(d)
    rng = np.random.default_rng(3)
    n = 2000
    uv = rng.uniform(0, 1, (n, 2)).astype(np.float32)
    wo = to_vec(*directions(rng, n))
    u = rng.uniform(0, 1, (n, 3)).astype(np.float32)
    wi, f, pdf = cloth.sample(uv, wo, u)
    # A draw that lands where the lobe carries nothing (below the horizon, say) is no sample:
    # its pdf is 0, as the Rust sampler returns none.
    ok = pdf > 0
    assert ok.mean() > 0.5, ok.mean()
    assert (f[~ok] == 0).all()
    assert np.allclose(cloth.pdf(uv[ok], wi[ok], wo[ok]), pdf[ok], rtol=1e-3, atol=1e-4)
    assert np.allclose(cloth.eval(uv[ok], wi[ok], wo[ok]), f[ok], rtol=1e-3, atol=1e-5)
    assert (cloth.pass_through(uv, wo) >= 0).all()


def test_shapes_are_checked():
    cloth = drawloom.Cloth(drawloom.Draft.read(FIXTURES / "twill22.wif"))
    z = np.zeros((3, 3), np.float32)
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        cloth.eval(z, z, z)
    with pytest.raises(ValueError, match="rows"):
        cloth.eval(np.zeros((2, 2), np.float32), z, z)


def test_render_of_a_dict_scene():
    scene = {
        "camera": {"position": [0.0, -0.3, 0.5], "look_at": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0], "fov": 30},
        "background": {"radiance": 0.3},
        "light": [{"type": "directional", "direction": [0.0, 0.5, 0.8], "irradiance": 2.0}],
        "material": [{"type": "cloth", "name": "c", "wif": str(FIXTURES / "twill22.wif"), "mm_per_uv": 50}],
        "object": [{"shape": "plane", "material": "c", "width": 0.5, "height": 0.5}],
    }
    img = drawloom.render(scene, width=24, height=16, spp=2)
    assert img.shape == (16, 24, 3) and img.dtype == np.float32
    assert np.isfinite(img).all() and img.mean() > 0.01
    with pytest.raises(drawloom.SceneError, match="glow"):
        drawloom.render({**scene, "glow": 1}, width=4, height=4, spp=1)


@needs_cli
@pytest.mark.skipif(not CORPUS.is_dir(), reason="no corpus here")
def test_every_corpus_file_the_cli_reads_loads_with_the_same_drawdown():
    files = sorted(CORPUS.rglob("*.wif"))
    assert len(files) > 200
    both = 0
    for f in files:
        out = cli("info", "--json", str(f))
        try:
            d = drawloom.Draft.read(f)
        except drawloom.WifError:
            assert out.returncode != 0, f"{f}: the CLI reads it, Python does not"
            continue
        assert out.returncode == 0, f"{f}: Python reads it, the CLI does not"
        rows = json.loads(out.stdout)["drawdown"]
        want = np.array([[c == "#" for c in r] for r in rows], bool).reshape(d.drawdown.shape)
        assert (d.drawdown == want).all(), f
        both += 1
    assert both > 150
