"""Type stubs of the psc extension module (a thin pyo3 layer over the psc Rust library)."""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

#: A problem: a dict (the problem file's JSON as Python objects), JSON text, or a file path.
Problem = Union[Mapping[str, Any], str, "os.PathLike[str]"]
PathArg = Union[str, "os.PathLike[str]"]
ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]

class InputError(ValueError):
    """Bad input, as the command line reports it (exit 2); str(e) == '<path> = <value>: <allowed>'."""

    path: str
    """JSON path of the offending field, e.g. 'plant.liquid.depth' ('(file)' for an unreadable file)."""
    value: str
    """The offending value as JSON text ('' when the field is missing)."""
    allowed: str
    """What is allowed."""
    file: Optional[str]
    """The problem file, or None for a dict or JSON text."""

class InternalError(RuntimeError):
    """An internal failure of psc (a bug; the command line's exit 1)."""

class BatchError(ValueError):
    """A batch or merge refused before anything ran (no files, collisions, a bad shard set)."""

class FileStatus(TypedDict):
    file: str
    path: str
    status: str  # 'ok' | 'bad_input' | 'internal'
    designs: Optional[int]
    error: Optional[str]

class Summary(TypedDict):
    total: int
    ok: int
    bad_input: int
    internal: int
    out: str
    files: List[FileStatus]
    written: List[str]

class Simulation(TypedDict):
    t: FloatArray
    theta: FloatArray
    q: FloatArray
    q_sum: FloatArray
    x: FloatArray

def run(problem: Problem, *, threads: Optional[int] = None, timings: bool = False) -> Dict[str, Any]:
    """The result contract of `psc run FILE`, parsed from the exact JSON text (see run_json)."""

def run_json(problem: Problem, *, threads: Optional[int] = None, timings: bool = False) -> str:
    """The result JSON text, byte for byte what `psc run FILE` prints."""

def batch(
    paths: Union[PathArg, Sequence[PathArg]],
    out: PathArg,
    *,
    threads: Optional[int] = None,
    shard: Union[str, Tuple[int, int], None] = None,
    timings: bool = False,
) -> Summary:
    """`psc batch PATH... --out DIR [--threads N] [--shard K/N]`."""

def merge(shard_dirs: Union[PathArg, Sequence[PathArg]], out: PathArg, *, timings: bool = False) -> Summary:
    """`psc merge SHARD_DIR... --out DIR`."""

class Design:
    """One design as functions of time over the whole manoeuvre (zero / at rest outside [0, T])."""

    @property
    def label(self) -> str: ...
    @property
    def status(self) -> str:
        """'ok', 'infeasible' or 'check_failed'."""
    @property
    def feasible(self) -> bool: ...
    @property
    def manoeuvre_time(self) -> Optional[float]: ...
    @property
    def result(self) -> Dict[str, Any]:
        """The design's entry of the result contract (without robustness)."""
    def acceleration(self, t: ArrayLike) -> FloatArray:
        """ü(t) in m/s², same shape as t."""
    def velocity(self, t: ArrayLike) -> FloatArray:
        """u̇(t) in m/s, same shape as t."""
    def position(self, t: ArrayLike) -> FloatArray:
        """u(t) − u(0) in m, same shape as t."""
    def simulate(self, dt: Optional[float] = None, nonlinear: bool = True) -> Simulation:
        """Simulation from rest on the problem's simulation plant (SI units)."""
    def sweep(self, parameter: str, factors: ArrayLike) -> FloatArray:
        """Vib% of TORB with parameter × (1 + factor), one value per factor."""

def design(problem: Problem, label: str, *, result: Optional[Mapping[str, Any]] = None) -> Design:
    """One design of a problem (computed, or taken from a run() result)."""

def sweep(problem: Problem, label: str, parameter: str, factors: ArrayLike) -> FloatArray:
    """design(problem, label).sweep(parameter, factors)."""

def identify(
    record: Union[ArrayLike, PathArg],
    y: Optional[ArrayLike] = None,
    *,
    modes: Optional[int] = None,
    signals: Optional[Sequence[str]] = None,
    t_from: Optional[float] = None,
    t_to: Optional[float] = None,
    plant: Optional[Problem] = None,
    fit: Optional[Sequence[str]] = None,
    design: Optional[str] = None,
) -> Dict[str, Any]:
    """`psc identify`: identify(t, y, modes=None) or identify(record) fits a free decay (each mode's
    estimates as {value, std_error, ci95}); identify(record, plant=problem, fit=[...]) fits the
    tank's depth, cable_length and/or damping_ratio. The JSON the command line prints, with numpy
    arrays added: 't' and each signal's 'fitted' (free decay), or 't' and 'fitted' {column: array}."""
