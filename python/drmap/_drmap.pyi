"""Type stubs of drmap's compiled module (re-exported by ``drmap``)."""

from collections.abc import Callable, Iterator, Mapping, Sequence
from os import PathLike
from typing import Any, Literal, Optional, Union

import numpy as np
import numpy.typing as npt

__version__: str
PRESETS: list[str]
"""The built-in arms ``Arm.preset`` knows: paper, paper-rod, pa10, panda, panda-mjcf."""

_Path = Union[str, PathLike[str]]
_Numbers = Union[Sequence[float], npt.ArrayLike, str]
_Progress = Union[bool, None, Callable[[int, int], Any]]
_Range = Union[str, tuple[float, float, int], Sequence[Union[float, int]]]

class Arm:
    """A robot arm: a serial chain of revolute and prismatic joints, planar (TOML, presets
    ``paper``, ``paper-rod``) or spatial (URDF, presets ``pa10``, ``panda``; MJCF, preset
    ``panda-mjcf``). Positions are in degrees (revolute) or metres (prismatic), q1 first. Load one
    with ``Arm.preset``, ``Arm.from_toml``, ``Arm.from_urdf`` or ``Arm.from_mjcf``."""

    @staticmethod
    def preset(
        name: str,
        *,
        tip: Optional[str] = None,
        task: Optional[Literal["position", "pose"]] = None,
        lock: Optional[Mapping[str, float]] = None,
        base: Optional[str] = None,
        gravity: Optional[float] = None,
    ) -> Arm:
        """A built-in arm: ``paper``, ``paper-rod`` (planar, 4 links), ``pa10``, ``panda``
        (spatial, URDF shipped with drmap), ``panda-mjcf`` (MuJoCo Menagerie's Panda, MJCF);
        ``tip``, ``task``, ``lock``, ``base`` cut their chain as for ``from_urdf``. Raises
        ValueError for an unknown name."""
    @staticmethod
    def from_toml(path: _Path, *, gravity: Optional[float] = None) -> Arm:
        """A planar arm from its TOML description (docs/conventions.md#planar-toml-format).
        Raises ValueError, naming the file, link and field, for a bad or missing file."""
    @staticmethod
    def from_urdf(
        path: _Path,
        *,
        tip: Optional[str] = None,
        task: Optional[Literal["position", "pose"]] = None,
        lock: Optional[Mapping[str, float]] = None,
        base: Optional[str] = None,
        gravity: Optional[float] = None,
        xacro_args: Optional[Mapping[str, str]] = None,
    ) -> Arm:
        """A spatial serial arm from a URDF file. ``tip``: the hand's link (needed where the
        tree branches); ``task``: "position" (3 rows, the default) or "pose" (6); ``lock``: the
        positions of joints off the chain, {name: degrees or metres} (default 0); ``base``: the
        chain's base link (default the root); ``gravity``: its magnitude along −z, m/s² (default
        9.81). A xacro file (``.xacro``, or the xacro namespace on its root) is expanded by the
        ``xacro`` program on the PATH (``pip install xacro``) with ``xacro_args`` {name: value}.
        Raises ValueError, naming the file, line and joint, for a bad file (and with xacro's
        message where it fails)."""
    @staticmethod
    def from_mjcf(
        path: _Path,
        *,
        tip: Optional[str] = None,
        task: Optional[Literal["position", "pose"]] = None,
        lock: Optional[Mapping[str, float]] = None,
        base: Optional[str] = None,
        gravity: Optional[float] = None,
    ) -> Arm:
        """A spatial serial arm from an MJCF file (MuJoCo's XML; its includes relative to it).
        ``tip``: the hand's body or site (needed where the tree branches); ``base``: the chain's
        base body (default the world body); ``task``, ``lock``, ``gravity`` as for
        ``from_urdf``. Joint armature is added to M's diagonal, damping is D. Raises ValueError,
        naming the file, line and element, for what drmap does not read (a mesh-derived inertia,
        a free or ball joint, an equality constraint or a body of several joints on the chain,
        …)."""
    @property
    def name(self) -> str:
        """The arm's name."""
    @property
    def n(self) -> int:
        """The number of movable joints."""
    @property
    def joint_names(self) -> list[str]:
        """The joints' names, q1 first (``q1``… for planar arms, the URDF's names otherwise)."""
    @property
    def units(self) -> list[Literal["deg", "m"]]:
        """Each joint's unit: ``deg`` (revolute) or ``m`` (prismatic)."""
    @property
    def limits(self) -> list[Optional[tuple[float, float]]]:
        """Each joint's (lower, upper) limits in degrees or metres; None for a continuous joint."""
    @property
    def planar(self) -> bool:
        """Whether the arm is planar: revolute joints about x, links along z at q = 0, moving in
        the y–z plane (a TOML arm, or a URDF written so), which the fast paths compute."""
    @property
    def columns(self) -> list[str]:
        """The names of the arrays ``eval`` returns, in order."""
    def eval(
        self,
        q: npt.ArrayLike,
        *,
        scale: float = 1.0,
        weights: Optional[_Numbers] = None,
        rank: Literal["generic", "numerical"] = "generic",
        rank_tol: float = 1e-9,
        reach_dir: Optional[_Numbers] = None,
        hand_axes: Literal["all", "trans", "rot"] = "all",
        progress: _Progress = None,
    ) -> dict[str, npt.NDArray[Any]]:
        """Every index of every link that has it at the configurations ``q`` (shape (..., n),
        degrees or metres), as ``drmap eval`` computes them (the f64 reference), bit for bit.

        Returns a dict from ``drmm_j``, ``rmm_j``, ``drmsi``, ``manip_j``, ``dynmanip_j``,
        ``reach_j`` (and ``within_limits``, bool, for URDF arms) to float64 arrays of shape
        ``q.shape[:-1]``, NaN where an index is undefined. ``scale`` and ``weights`` shape the
        DRMSI; ``rank`` "generic" or "numerical" (with ``rank_tol``); ``reach_dir`` the
        direction of reach_j (x, y, z; or y, z for a planar arm, default +z); ``hand_axes``
        which rows of a pose task the hand's own indices take ("all", "trans" or "rot", as
        ``drmap eval --axes``). The products' ``_minsv_j`` and ``_invcond_j`` follow them.
        ``progress`` as for ``map`` (by default a bar only for more than 4096 rows). Raises
        ValueError for a wrong shape or a non-finite position."""
    def map(
        self,
        axes: Optional[Mapping[str, _Range]] = None,
        *,
        set: Optional[Mapping[str, Union[str, float]]] = None,
        slice: Optional[_Path] = None,
        index: Union[str, Sequence[str], None] = None,
        links: Union[int, Sequence[int], None] = None,
        backend: Literal["auto", "gpu", "cpu", "reference"] = "auto",
        precision: Literal["f32", "f64"] = "f32",
        shard: Union[str, tuple[int, int], None] = None,
        scale: float = 1.0,
        weights: Optional[_Numbers] = None,
        rank: Literal["generic", "numerical"] = "generic",
        reach_dir: Optional[_Numbers] = None,
        hand_axes: Literal["all", "trans", "rot"] = "all",
        ignore_limits: bool = False,
        adapter: Optional[str] = None,
        progress: _Progress = None,
    ) -> Map:
        """Maps indices over a slice of configuration space, as ``drmap map`` does, in memory.

        ``axes`` {joint: (from, to, steps)} (or "from:to:steps") sweeps 1 to 3 joints, named
        ``qK`` or by their own (URDF) names, in degrees or metres, sampled like numpy.linspace; ``set`` {joint: expression} fixes the others or
        sets them to linear expressions of the axes ("-q2/2", 30); joints neither swept nor set
        are 0. ``slice`` names a built-in slice ("paper") or a slice file (TOML) instead, whose
        axes ``axes`` may replace. ``index``: drmm, rmm, drmsi, manip, dynmanip, reach, and the menu beside each
        product (``drmm_minsv``, ``drmm_invcond``, ``manip_minsv``, …; docs/indices.md) (default
        drmm); ``links``: their links (default every link each exists for). ``backend``: "auto"
        (a GPU if there is a hardware one, else the CPU fast path), "gpu", "cpu" or
        "reference" (the literal f64 formulas); ``precision`` of gpu and cpu (the reference
        computes in f64). ``shard`` "K/N" or (K, N): part K of N of the grid's cells, a 1-D
        array. ``progress``: None (the default) or True draws a tqdm bar (where tqdm is
        installed) once a map lasts more than a second; False none; or a callable taking
        (done, total), called at most every 0.1 s and at the end (an exception it raises
        stops the map). The interpreter
        is released while the map computes; Ctrl-C stops it with KeyboardInterrupt.

        Raises ValueError (bad arguments, with the command line's message) or RuntimeError (the
        GPU device or adapter)."""
    def simulate(
        self,
        q0: _Numbers,
        *,
        duration: float,
        dt: float,
        policy: Literal["free", "hold", "drm-push"] = "free",
        qd0: Optional[_Numbers] = None,
        link: Optional[int] = None,
        dir: Optional[_Numbers] = None,
        hand_acc: Optional[_Numbers] = None,
        progress: _Progress = None,
    ) -> dict[str, npt.NDArray[np.float64]]:
        """Integrates the arm's dynamics from ``q0`` (degrees or metres; ``qd0`` their rates,
        default at rest) for ``duration`` s in RK4 steps of ``dt`` s, as ``drmap simulate``
        does, under ``policy``: "free" (τ = 0), "hold" (τ = g(q)) or "drm-push" (the paper's
        §3.2: the hand's task accelerates at ``hand_acc``, default 0, while the point of
        ``link``, default 2, is pushed hardest along ``dir``, default +z).

        Returns ``t`` (S,), ``q`` and ``qd`` (S, n) in degrees (metres) and per second, and
        ``points`` (S, n, 3): every link's point, the hand last, in metres (x = 0 for a planar
        arm). ``progress`` as for ``map`` (by default a bar only for 10 000 samples or more).
        Raises ValueError for bad arguments, RuntimeError if the state diverges."""

    def kinematics(self, q: _Numbers) -> dict[str, npt.NDArray[np.float64]]:
        """The kinematics at ``q`` (degrees or metres, q1 first), in SI units (rad, m):
        ``skeleton`` (n+1, 3), joint 1's origin then every link's point, the hand last;
        ``link_jacobians`` (n, 3, n), the Jacobian of each link's point; ``task_jacobian``
        (3 or 6, n), the hand's task ([linear; angular] for a pose task). Raises ValueError
        for a q of the wrong length."""
    def dynamics(
        self,
        q: _Numbers,
        *,
        qd: Optional[_Numbers] = None,
        tau: Optional[_Numbers] = None,
    ) -> dict[str, npt.NDArray[np.float64]]:
        """The dynamics at ``q`` (degrees or metres) moving at ``qd`` (per second, default at
        rest), in SI units: ``M`` (n, n), armature included, ``h`` (Coriolis and centrifugal torques), ``g``
        (gravity torques), ``damping`` (D q̇) and ``qdd``, the acceleration under the joint
        torques ``tau`` (N m or N, default 0): M q̈ + h + g + D q̇ = τ. Raises ValueError for
        arguments of the wrong length, or where M is singular."""

class Map(Mapping[str, npt.NDArray[Any]]):
    """The maps of one ``Arm.map`` call: a read-only mapping from each map's name (``drmm_2``,
    …) to its numpy array (the grid's shape, axes in the order given; float32 or float64; NaN
    where the index is undefined; the very vector the engine filled, not a copy)."""

    def __getitem__(self, key: str) -> npt.NDArray[Any]: ...
    def __len__(self) -> int: ...
    def __iter__(self) -> Iterator[str]: ...
    def __contains__(self, key: object) -> bool: ...
    def keys(self) -> list[str]:  # type: ignore[override]
        """The maps' names, in the order asked for."""
    def values(self) -> list[npt.NDArray[Any]]:  # type: ignore[override]
        """The arrays, in the order of ``keys()``."""
    def items(self) -> list[tuple[str, npt.NDArray[Any]]]:  # type: ignore[override]
        """(name, array) pairs, in the order of ``keys()``."""
    def get(self, key: str, default: Any = None) -> Any:
        """The array of ``key``, or ``default``."""
    @property
    def axes(self) -> dict[str, npt.NDArray[np.float64]]:
        """Each axis' sample values in degrees, {name: array}, in the order of the arrays'
        dimensions."""
    @property
    def meta(self) -> dict[str, Any]:
        """What map.json holds: the arm, the slice, the options, the backend and precision,
        each map's statistics and peak, and the timings."""
    @property
    def notes(self) -> list[str]:
        """What the command line would have printed on the way (which backend ``auto`` chose,
        and why)."""
    @property
    def shape(self) -> tuple[int, ...]:
        """The arrays' shape."""

def explore(
    arm: Arm,
    *,
    axes: Optional[Mapping[str, _Range]] = None,
    set: Optional[Mapping[str, Union[float, str]]] = None,
    index: str = "drmm",
    link: Optional[int] = None,
    backend: Literal["auto", "gpu", "cpu", "reference"] = "auto",
    precision: Literal["f32", "f64"] = "f32",
    bind: str = "127.0.0.1",
    port: int = 0,
    max_cells: int = 4194304,
    open: bool = False,
) -> str:
    """Serves ``drmap explore``'s page for ``arm`` on a local HTTP server, on a thread of its
    own, and returns its URL (``http://127.0.0.1:PORT/``). ``axes`` ({joint: (from, to, steps)},
    two of them) and ``set`` ({joint: value or expression}) give the starting slice (default: as
    ``drmap explore`` chooses it), ``index`` and ``link`` the starting map, ``backend`` and
    ``precision`` how maps are computed; ``bind`` (loopback unless told), ``port`` (0: a free
    one) and ``max_cells`` (the largest map served) as for ``drmap explore``; ``open`` opens it
    in the default browser. The server lives until the interpreter exits; the arm's task is its
    own. Raises ValueError for a bad view, with the command line's message."""
