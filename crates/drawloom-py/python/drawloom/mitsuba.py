"""drawloom's cloth as a Mitsuba 3 BSDF, ``drawloom_cloth``.

    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")          # or "scalar_rgb"
    import drawloom.mitsuba
    drawloom.mitsuba.register()
    bsdf = mi.load_dict({"type": "drawloom_cloth", "filename": "towel.wif", "mm_per_uv": 100.0})

In XML: ``<bsdf type="drawloom_cloth"><string name="filename" value="towel.wif"/>
<float name="mm_per_uv" value="100"/></bsdf>`` (after ``register()`` in the same process).

Properties:

- ``filename`` (string): the WIF draft.
- ``mm_per_uv`` (float, default 100): millimetres of cloth a unit of the mesh's UV spans.
- ``footprint`` (float, default 0): the footprint radius in millimetres used where the
  interaction carries no UV partials. Mitsuba's integrators do not compute ray differentials
  for a BSDF by default, so this is the usual case: 0 gives the close-up model, a
  garment-scale value (a few mm) the distant one. Where ``si.duv_dx`` and ``si.duv_dy`` are
  set, the footprint is half their mean length, in millimetres.
- ``epi``, ``ppi``, ``thickness`` are not read here: set the sett in the draft.
- Any cloth parameter ``drawloom params`` lists (``tau``, ``warp``, ``twist``, …), as a string
  or a float.

``register()`` turns off Dr.Jit's symbolic loops and calls in the JIT (``llvm``, ``cuda``)
variants: a BSDF that goes through numpy needs the wavefront's values, so the integrator runs
evaluated, one wavefront at a time.

Wavefronts go through the batched calls: each ``eval``, ``pdf`` and ``sample`` turns the
whole wavefront into numpy arrays, evaluates it in Rust with the GIL released, and hands the
result back. The scalar variants do the same with arrays of one.

Frames. Mitsuba's shading frame has ``s`` along ``dp/du``, ``t`` along ``dp/dv`` and ``n`` out
of the surface. drawloom's local frame has ``x`` along the warp (fabric ``y``, the mesh's ``v``)
and ``y`` across it (fabric ``x``, the mesh's ``u``), so a direction ``(s, t, n)`` is
``(t, s, n)`` to the cloth, and back. Mitsuba's ``si.wi`` points to the viewer (drawloom's
``wo``), and the ``wo`` of ``eval`` to the light (drawloom's ``wi``).

The gaps are a null lobe. Of the light that reaches the cloth, the share ``pass_through(wo)``
goes straight on, unchanged in direction. ``sample`` chooses that lobe with probability equal
to its luminance and reports it as ``BSDFFlags.Null``. This is stochastic alpha, and Mitsuba's
integrators take it as they take a ``mask`` BSDF.
"""

import numpy as np

from ._drawloom import Cloth, Draft

_registered = False


def _np(x, n=None):
    a = np.asarray(x, dtype=np.float32).reshape(-1)
    if n is not None and a.size == 1 and n > 1:
        a = np.full(n, a[0], np.float32)
    return a


def _has(props, name):
    # Mitsuba 3.6 and later: `name in props`; before, `has_property`.
    return name in props if hasattr(props, "keys") else props.has_property(name)


def _names(props):
    return list(props.keys()) if hasattr(props, "keys") else props.property_names()


def register():
    """Register ``drawloom_cloth`` with Mitsuba (call after ``mi.set_variant``)."""
    global _registered
    import drjit as dr
    import mitsuba as mi

    SCALAR = mi.variant().startswith("scalar")
    if not SCALAR:
        # The BSDF hands whole wavefronts to Rust through numpy, which needs their values: the
        # JIT variants must run loops and calls evaluated (wavefront by wavefront), not
        # recorded symbolically.
        dr.set_flag(dr.JitFlag.SymbolicLoops, False)
        dr.set_flag(dr.JitFlag.SymbolicCalls, False)

    class DrawloomCloth(mi.BSDF):
        def __init__(self, props):
            mi.BSDF.__init__(self, props)
            params = {}
            self.filename = str(props["filename"])
            self.mm_per_uv = float(props["mm_per_uv"]) if _has(props, "mm_per_uv") else 100.0
            self.footprint = float(props["footprint"]) if _has(props, "footprint") else 0.0
            for name in _names(props):
                if name in ("filename", "mm_per_uv", "footprint"):
                    continue
                params[name] = props[name]
            self.cloth = Cloth(Draft.read(self.filename), **params)
            reflect = mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.FrontSide | mi.BSDFFlags.BackSide
            transmit = mi.BSDFFlags.DiffuseTransmission | mi.BSDFFlags.FrontSide | mi.BSDFFlags.BackSide
            null = mi.BSDFFlags.Null | mi.BSDFFlags.FrontSide | mi.BSDFFlags.BackSide
            self.m_components = [reflect, transmit, null]
            self.m_flags = reflect | transmit | null

        # Mitsuba's (s, t, n) to drawloom's (x, y, z): swap the first two.
        @staticmethod
        def _local(v):
            return np.stack([_np(v.y), _np(v.x), _np(v.z)], 1)

        def _inputs(self, si):
            wo = self._local(si.wi)
            n = wo.shape[0]
            uv = np.stack([_np(si.uv.x, n), _np(si.uv.y, n)], 1) * np.float32(self.mm_per_uv)
            dx = np.hypot(_np(si.duv_dx.x, n), _np(si.duv_dx.y, n))
            dy = np.hypot(_np(si.duv_dy.x, n), _np(si.duv_dy.y, n))
            fp = 0.25 * (dx + dy) * np.float32(self.mm_per_uv)
            fp = np.where(fp > 0, fp, np.float32(self.footprint)).astype(np.float32)
            return uv.astype(np.float32), wo.astype(np.float32), fp

        def _color(self, a):
            if SCALAR:
                return mi.Color3f(float(a[0, 0]), float(a[0, 1]), float(a[0, 2]))
            return mi.Color3f(mi.Float(a[:, 0]), mi.Float(a[:, 1]), mi.Float(a[:, 2]))

        def _vec(self, a):
            # drawloom's (x, y, z) back to Mitsuba's (s, t, n).
            if SCALAR:
                return mi.Vector3f(float(a[0, 1]), float(a[0, 0]), float(a[0, 2]))
            return mi.Vector3f(mi.Float(a[:, 1]), mi.Float(a[:, 0]), mi.Float(a[:, 2]))

        def _float(self, a):
            if SCALAR:
                return mi.Float(float(a[0]))
            return mi.Float(a)

        def _uint(self, a):
            if SCALAR:
                return mi.UInt32(int(a[0]))
            return mi.UInt32(a)

        def eval(self, ctx, si, wo, active=True):
            uv, v, fp = self._inputs(si)
            wi = self._local(wo)
            f = self.cloth.eval(uv, wi, v, fp)
            # Mitsuba's eval carries the cosine of the light's direction.
            f = f * np.abs(wi[:, 2:3])
            return dr.select(active, self._color(f), 0.0)

        def pdf(self, ctx, si, wo, active=True):
            uv, v, fp = self._inputs(si)
            wi = self._local(wo)
            p = self.cloth.pdf(uv, wi, v, fp)
            # The null lobe takes its share of the draws: the others' density shrinks by it.
            keep = 1.0 - self._pass_prob(uv, v, fp)
            return dr.select(active, self._float(p * keep), 0.0)

        def eval_pdf(self, ctx, si, wo, active=True):
            return self.eval(ctx, si, wo, active), self.pdf(ctx, si, wo, active)

        def _pass_prob(self, uv, v, fp):
            t = self.cloth.pass_through(uv, v, fp)
            return np.clip(0.2126 * t[:, 0] + 0.7152 * t[:, 1] + 0.0722 * t[:, 2], 0.0, 1.0)

        def sample(self, ctx, si, sample1, sample2, active=True):
            uv, v, fp = self._inputs(si)
            n = v.shape[0]
            u1 = _np(sample1, n)
            u2 = np.stack([_np(sample2.x, n), _np(sample2.y, n)], 1)
            through = self.cloth.pass_through(uv, v, fp)
            p_null = self._pass_prob(uv, v, fp)
            null = u1 < p_null
            # The lobe choice's number, stretched back over [0, 1) for the other lobes.
            u_lobe = np.where(null, 0.0, (u1 - p_null) / np.maximum(1.0 - p_null, 1e-6)).astype(np.float32)
            u = np.stack([u_lobe, u2[:, 0], u2[:, 1]], 1).astype(np.float32)
            wi, f, pdf = self.cloth.sample(uv, v, u, fp)
            keep = 1.0 - p_null
            weight = np.where(
                pdf[:, None] > 0, f * np.abs(wi[:, 2:3]) / np.maximum(pdf[:, None] * keep[:, None], 1e-12), 0.0
            )
            weight = np.where(null[:, None], through / np.maximum(p_null[:, None], 1e-12), weight)
            wi = np.where(null[:, None], -v, wi)
            pdf_out = np.where(null, p_null, pdf * keep).astype(np.float32)
            bs = mi.BSDFSample3f()
            bs.wo = self._vec(wi.astype(np.float32))
            bs.pdf = self._float(pdf_out)
            bs.eta = 1.0
            refl = wi[:, 2] * v[:, 2] > 0
            kinds = np.where(
                null,
                int(mi.BSDFFlags.Null),
                np.where(refl, int(mi.BSDFFlags.GlossyReflection), int(mi.BSDFFlags.DiffuseTransmission)),
            ).astype(np.uint32)
            bs.sampled_type = self._uint(kinds)
            bs.sampled_component = self._uint(np.where(null, 2, np.where(refl, 0, 1)).astype(np.uint32))
            weight = np.where((pdf_out > 0)[:, None], weight, 0.0).astype(np.float32)
            return (bs, dr.select(active, self._color(weight), 0.0))

        def to_string(self):
            return f"DrawloomCloth[filename={self.filename!r}, mm_per_uv={self.mm_per_uv}]"

    mi.register_bsdf("drawloom_cloth", lambda props: DrawloomCloth(props))
    _registered = True
