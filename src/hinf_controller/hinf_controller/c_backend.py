"""The exported C controller in the loop: :func:`.design.export_c.write_c` compiled by gcc, loaded by ctypes.

:class:`CStateSpaceController` is a drop-in for :class:`.runtime.StateSpaceController` as the node and the
in-process loop use it (the controller protocol's ``compute``, ``update``, ``reset``, and ``notice``,
``weak_variant``, ``estimator.l_th_h``, ``state``), computed by the very C a DSP would run: float32 by default
(``real="float32"``, the F28379D's FPU), double on request. The inputs are rounded to the C type on the way in, as
an ADC result converted to float is.

The library is built once per design and reused: ``<cache>/<sha256 of the design file>/`` holds the generated
``.h``/``.c`` and ``lib<name>_<real>_<sha256 of the source>.so`` (named by its source, so a changed exporter builds
anew and a process never reloads a stale library under the same name). ``<cache>`` is ``$GFVSI_CACHE_DIR`` or
``$XDG_CACHE_HOME/gfvsi`` (``~/.cache/gfvsi``), never the source tree; a lock on the design's directory lets
concurrent nodes build it once.
"""

from __future__ import annotations

import ctypes
import fcntl
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Literal

import numpy as np

from gfvsi_common.controller import Sensed

from .design.export_c import write_c
from .design_file import Design
from .runtime import StateSpaceController, switch_notice

__all__ = ["BACKENDS", "GCC_FLAGS", "REALS", "CBackendError", "CStateSpaceController", "build_library", "cache_dir",
           "make_controller"]

Real = Literal["float32", "float64"]
#: The build as issue #28 asks for it: C99, warnings are errors.
GCC_FLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC")
_NAME = "hinf_controller"
_TYPES = {"float32": ctypes.c_float, "float64": ctypes.c_double}
#: What computes the step: the Python runtime or its C export.
BACKENDS = ("python", "c")
REALS: tuple[Real, ...] = ("float32", "float64")


class CBackendError(ValueError):
    """The C back-end cannot be built (no gcc, a failed build); the message says what to do."""


def cache_dir() -> Path:
    """Return the root of the build cache (``$GFVSI_CACHE_DIR``, else ``$XDG_CACHE_HOME/gfvsi``, ``~/.cache/gfvsi``)."""
    if explicit := os.environ.get("GFVSI_CACHE_DIR"):
        return Path(explicit)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "gfvsi"


def build_library(design: Design, design_digest: str, real: Real = "float32", cache: Path | None = None) -> Path:
    """Export ``design`` to C and compile it with :data:`GCC_FLAGS`, or reuse the cached build; return the library.

    Parameters
    ----------
    design : Design
    design_digest : str
        The sha256 (hex) of the design file's bytes: the cache key.
    real : {"float32", "float64"}
        The C type of every number (``-DHINF_CONTROLLER_DOUBLE`` for float64).
    cache : Path, optional
        Root of the cache (default :func:`cache_dir`).

    Raises
    ------
    CBackendError
        gcc is not on PATH or the build fails.
    ExportError
        The design cannot be exported exactly (:func:`.design.export_c.export_problems`).
    """
    if real not in _TYPES:
        raise CBackendError(f"real must be one of {sorted(_TYPES)}, got {real!r}")
    gcc = shutil.which("gcc")
    if gcc is None:
        raise CBackendError("the C back-end needs gcc on PATH to build the exported controller (install gcc, e.g. "
                            "'apt-get install gcc', or run with backend 'python')")
    directory = (cache or cache_dir()) / "c_backend" / design_digest[:16]
    directory.mkdir(parents=True, exist_ok=True)
    with open(directory / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released with the file: one build per design, whoever comes first
        with tempfile.TemporaryDirectory(dir=directory) as scratch:
            header, source = write_c(design, scratch, _NAME)
            flags = (*GCC_FLAGS, *(["-DHINF_CONTROLLER_DOUBLE"] if real == "float64" else []))
            key = hashlib.sha256(header.read_bytes() + source.read_bytes() + " ".join(flags).encode()).hexdigest()
            library = directory / f"lib{_NAME}_{real}_{key[:16]}.so"
            if library.is_file():
                return library
            built = Path(scratch) / library.name
            done = subprocess.run([gcc, *flags, str(source), "-o", str(built), "-lm"], capture_output=True, text=True,
                                  timeout=300, check=False)
            if done.returncode != 0:
                first = (done.stderr.strip().splitlines() or ["(no output)"])[0]
                raise CBackendError(f"gcc could not build the exported controller ({' '.join(flags)}): {first}")
            for file in (header, source):
                os.replace(file, directory / file.name)
            os.replace(built, library)  # atomic: a library of this name is always complete
    return library


class _Estimate:
    """The C estimator's last accepted estimate, read as :class:`.grid_estimate.GridInductanceEstimator`'s."""

    def __init__(self, owner: CStateSpaceController) -> None:
        self._owner = owner

    @property
    def l_th_h(self) -> float | None:
        """The last accepted L_Th estimate in H, None before the first."""
        return self._owner._estimate()[0]

    @property
    def r_th_ohm(self) -> float | None:
        """The last accepted R_Th estimate in Ohm, None before the first."""
        return self._owner._estimate()[1]


class CStateSpaceController:
    """The compiled C export of ``design`` on :mod:`gfvsi_common.controller`'s protocol.

    A drop-in for :class:`.runtime.StateSpaceController`. The C has one function per period that commits the step
    (``<name>_track(state, v_applied, ...)``, the port of compute and update in one): :meth:`compute` runs it on a copy
    of the state's bytes, :meth:`update` on the state itself with the command the bridge got.

    Parameters
    ----------
    design : Design
    v_limit : float
        The C state's saturation in V (the dc-bus voltage), which its own ``<name>_step`` applies on a DSP.
    design_digest : str
        sha256 (hex) of the design file's bytes (the build cache's key).
    real : {"float32", "float64"}
    cache : Path, optional
        Root of the build cache (default :func:`cache_dir`).
    """

    def __init__(self, design: Design, v_limit: float, design_digest: str, real: Real = "float32",
                 cache: Path | None = None) -> None:
        if not (np.isfinite(v_limit) and v_limit > 0):
            raise ValueError(f"v_limit must be a positive number of volts, got {v_limit!r}")
        self.library = build_library(design, design_digest, real, cache)
        self.design = design
        self.design_box = design.design_box
        self.inputs = StateSpaceController.sensed_inputs(design)
        self.v_limit = float(v_limit)
        self.backend = f"c {real}"
        lib = ctypes.CDLL(str(self.library))
        c_real = _TYPES[real]
        pointer = ctypes.c_void_p
        signatures: dict[str, tuple[object, list[object]]] = {
            "init": (None, [pointer, c_real]), "reset": (None, [pointer]),
            "track": (c_real, [pointer, c_real, c_real, c_real, c_real]), "state_bytes": (ctypes.c_size_t, [])}
        if design.schedule is not None:
            signatures |= {"weak_variant": (ctypes.c_int, [pointer]),
                           "estimate": (ctypes.c_int, [pointer, ctypes.POINTER(c_real), ctypes.POINTER(c_real)])}
        for name, (restype, argtypes) in signatures.items():
            function = getattr(lib, f"{_NAME}_{name}")
            function.restype, function.argtypes = restype, argtypes
        self._lib = lib
        self._size = lib.hinf_controller_state_bytes()
        self._state = ctypes.create_string_buffer(self._size)
        self._scratch = ctypes.create_string_buffer(self._size)
        self._state_address = ctypes.addressof(self._state)
        self._scratch_address = ctypes.addressof(self._scratch)
        self._real = c_real
        self._l_th, self._r_th = c_real(), c_real()
        # the struct's first member is x[ORDER] (export_c's header)
        self._x: np.ndarray = np.frombuffer(memoryview(self._state).cast("B"),
                                            dtype=np.dtype(np.float32 if real == "float32" else np.float64),
                                            count=design.order)
        self._c_track = lib.hinf_controller_track
        self._pending: Sensed | None = None
        self._v = 0.0
        self._notice: str | None = None
        self._weak_variant = False
        if design.schedule is not None:
            self._c_weak_variant = lib.hinf_controller_weak_variant
            self.estimator = _Estimate(self)
        lib.hinf_controller_init(self._state_address, self.v_limit)

    @property
    def state(self) -> np.ndarray:
        """A copy of the controller state x (float64), shape (n,)."""
        state: np.ndarray = self._x.astype(np.float64)
        return state

    @property
    def weak_variant(self) -> bool:
        """Whether the weak-grid realisation runs (always False without a schedule)."""
        return self.design.schedule is not None and bool(self._c_weak_variant(self._state_address))

    def _estimate(self) -> tuple[float | None, float | None]:
        known = self._lib.hinf_controller_estimate(self._state_address, ctypes.byref(self._l_th),
                                                   ctypes.byref(self._r_th))
        return (float(self._l_th.value), float(self._r_th.value)) if known else (None, None)

    def reset(self) -> None:
        """Zero the state, restart the schedule and its estimator, forget a step computed but not committed."""
        self._lib.hinf_controller_reset(self._state_address)
        self._pending, self._notice, self._weak_variant = None, None, False

    def compute(self, sensed: Sensed) -> float:
        """Return the C's unconstrained command (V) of this step; the state is left as it was."""
        if sensed is self._pending:
            return self._v
        ctypes.memmove(self._scratch_address, self._state_address, self._size)  # the step runs on a copy
        v = float(self._c_track(self._scratch_address, 0.0, sensed.i_ref, sensed.i_inv, sensed.v_pcc))
        self._pending, self._v = sensed, v
        return v

    def update(self, v_applied: float) -> None:
        """Commit the step last computed with the command ``v_applied`` (V) that reached the bridge.

        Raises
        ------
        RuntimeError
            No step was computed since the last update or reset.
        """
        sensed = self._pending
        if sensed is None:
            raise RuntimeError("update() without compute(): there is no step to commit")
        self._pending = None
        self._c_track(self._state_address, v_applied, sensed.i_ref, sensed.i_inv, sensed.v_pcc)
        if self.design.schedule is not None:
            weak = self.weak_variant
            self._notice = None if weak == self._weak_variant else switch_notice(weak, self.estimator.l_th_h)
            self._weak_variant = weak

    def notice(self) -> str | None:
        """Say so once the step just committed changed the running realisation (with the L_Th estimate)."""
        return self._notice


def make_controller(design: Design, design_file: str | Path, v_limit: float, backend: str = "python",
                    real: str = "float32") -> StateSpaceController | CStateSpaceController:
    """Build the controller of ``design`` (read from ``design_file``) on ``backend``.

    ``backend`` is one of :data:`BACKENDS`; ``real`` (one of :data:`REALS`) is the C back-end's number type;
    ``v_limit`` (V, the dc-bus voltage) the C state's own saturation.

    Raises
    ------
    ValueError
        An unknown back-end or type; :class:`CBackendError` if the C cannot be built.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {list(BACKENDS)}, got {backend!r}")
    if backend == "python":
        return StateSpaceController(design)
    if real not in REALS:
        raise ValueError(f"the C back-end's real type must be one of {list(REALS)}, got {real!r}")
    digest = hashlib.sha256(Path(design_file).read_bytes()).hexdigest()
    return CStateSpaceController(design, v_limit, digest, "float32" if real == "float32" else "float64")
