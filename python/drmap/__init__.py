"""Dynamic Reconfiguration Manipulability maps and indices of redundant robot arms.

Planar arms (TOML, the presets ``paper`` and ``paper-rod``) and spatial serial arms (URDF, the
presets ``pa10`` and ``panda``), numpy in and out, computed by the Rust crate ``drmap``: maps on
the GPU (WGSL) or the CPU fast path, exact indices from the f64 reference. See the README's
Python section and README.md#python.

>>> import drmap
>>> arm = drmap.Arm.preset("paper")
>>> arm.n, arm.joint_names
(4, ['q1', 'q2', 'q3', 'q4'])
"""

from collections.abc import Mapping as _Mapping

from ._drmap import PRESETS, Arm, Map, __version__, explore

# A Map is a read-only mapping from names to arrays: isinstance(m, Mapping) holds, and dict(m)
# works as for any mapping.
_Mapping.register(Map)

__all__ = ["Arm", "Map", "PRESETS", "__version__", "explore"]
