"""stiffmap: stiffness and natural frequencies of the planar 2RSS+PPaP parallel manipulator,
the paper's lumped model and a beam finite-element reference (docs/python.md).

    import stiffmap
    cfg = stiffmap.Config().set("material.E_GPa", 70)
    r = stiffmap.point(0.0, 0.55, cfg)       # the document of `stiffmap point --json`
    m = stiffmap.map(cfg, region_mm=(-100, 100, 500, 600), step_mm=25)   # map.csv's columns
"""
from ._stiffmap import Config, map, point

__all__ = ["Config", "point", "map"]
