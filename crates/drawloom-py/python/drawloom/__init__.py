"""drawloom: woven cloth from weaving drafts.

Read a WIF draft, look at its weave maps, evaluate and sample the cloth BSDF in batches, and
render scenes, with numpy arrays in and out::

    import numpy as np
    import drawloom

    draft = drawloom.Draft.read("towel.wif")
    draft.drawdown            # bool[picks, ends], True where the warp is up
    cloth = drawloom.Cloth(draft, warp="silk")
    n = 4
    uv = np.zeros((n, 2), np.float32)                  # fabric millimetres
    wi = np.tile(np.float32([0.0, 0.6, 0.8]), (n, 1))  # local frame, z out of the front
    wo = np.tile(np.float32([0.0, -0.6, 0.8]), (n, 1))
    cloth.eval(uv, wi, wo, footprint=0.0)               # float32[n, 3]

`drawloom.mitsuba.register()` makes the cloth a Mitsuba 3 BSDF, ``drawloom_cloth``.
"""

from ._drawloom import (  # noqa: F401
    Cloth,
    Draft,
    ParamError,
    SceneError,
    WeaveMaps,
    WifError,
    __version__,
    render,
)

__all__ = [
    "Cloth",
    "Draft",
    "ParamError",
    "SceneError",
    "WeaveMaps",
    "WifError",
    "render",
    "__version__",
]
