"""Type stubs of the psc extension module (a thin pyo3 layer over the psc Rust library).

The TypedDicts below are the result contract (README "Result files"): every key psc writes,
SI units. Classes marked total=False hold keys that appear only where they apply (a design
without a command has no `tau`, a plant without lateral modes no `lateral_frequencies`);
python/tests/test_stubs.py checks these declarations against the committed results.
"""

import os
from typing import Any, Callable, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

#: A problem: a dict (the problem file's JSON as Python objects; numpy scalars and 1-D arrays
#: allowed), JSON text, or a file path. At most 4 MiB of JSON.
Problem = Union[Mapping[str, Any], str, "os.PathLike[str]"]
PathArg = Union[str, "os.PathLike[str]"]
ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
#: None (quiet), True (a bar on stderr; tqdm when installed), or progress(done, total).
ProgressArg = Union[None, bool, Callable[[int, int], Any]]

DesignStatus = Literal["ok", "infeasible", "check_failed"]
FileStatusName = Literal["ok", "bad_input", "simulation", "internal"]
SweepParameter = Literal["depth", "cable_length", "frequency", "hoist_end"]
HoistDesign = Literal["aware", "start", "mean"]
Table = Literal["designs", "sweeps", "frontier", "monte_carlo"]
Smoothness = Literal["unsmooth", "semismooth", "smooth"]
Shaper = Literal["zv", "mzv", "zvd", "zvdd", "ei", "2hump_ei", "3hump_ei"]
Reference = Literal["step"]
ActiveConstraint = Literal["max_acceleration", "max_jerk", "velocity (tau >= v_f/a_max)", "rows", "program", "solver", "policy"]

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

class SimulationError(InputError):
    """A simulation of an accepted problem that could not be completed (exit 2); path '(problem)'."""

class InternalError(RuntimeError):
    """An internal failure of psc (a bug; the command line's exit 1); panics are raised as this."""

class BatchError(ValueError):
    """A batch or merge refused before anything ran (no files, collisions, a bad shard set)."""

# --- the result contract --------------------------------------------------------------------

class PlantSummary(TypedDict, total=False):
    kind: str
    coordinates: int
    natural_frequencies: List[float]  # rad/s
    lateral_frequencies: List[float]
    pendulum_frequency: float
    sloshing_masses: List[float]  # kg
    liquid_mass: float  # kg

class SimulationSummary(TypedDict, total=False):
    coordinates: int
    modes: int
    natural_frequencies: List[float]
    model: str
    integrator: str
    dt: float  # s
    rtol: float
    atol: float

class Metrics(TypedDict, total=False):
    q_rms_mm: float
    peak_surface_mm: float
    peak_swing: float  # rad
    vib_amp: float
    vib_pct_of_torb: float
    reference: Reference

class SweepReport(TypedDict, total=False):
    points: List[List[float]]  # [relative factor, Vib%]
    width: float
    band: List[float]
    open: bool
    step_reference_factors: List[float]

class GridReport(TypedDict, total=False):
    depth_factors: List[float]
    cable_factors: List[float]
    vib_pct: List[List[float]]  # [cable][depth]
    step_reference_cells: List[List[int]]

class MonteCarloReport(TypedDict, total=False):
    samples: int
    seed: int
    within_tolerance: float
    within_tolerance_ci95: List[float]
    mean: float
    p50: float
    p95: float
    max: float
    step_reference_samples: int

class Robustness(TypedDict, total=False):
    tolerance_pct: float
    depth: SweepReport
    cable_length: SweepReport
    frequency: SweepReport
    hoist_end: SweepReport  # hoisting plants: l_end → l₀ + (1 + f)(l_end − l₀)
    grid: GridReport
    monte_carlo: MonteCarloReport

class EndCheck(TypedDict):
    distance_error_m: float  # u(T) − d, m (Gauss–Legendre quadrature of ü)
    end_velocity: float  # u̇(T), m/s

class BaselineResult(TypedDict, total=False):
    label: str  # 'torb', a Shaper or a baseline's own label
    modes: List[int]  # only where designed on chosen modes
    hoist: HoistDesign  # hoisting plants: the length the shaper is designed at ('mean', 'start')
    manoeuvre_time: float
    max_abs_acceleration: float
    metrics: Metrics
    linear_residual: float
    check: EndCheck
    impulses: List[List[float]]  # [time s, amplitude]
    design_frequencies: List[float]
    steps: List[List[float]]  # [time s, Δü]
    robustness: Robustness

class SolverReport(TypedDict, total=False):
    status: str
    iterations: int
    objective: float
    solve_time_s: float  # only with timings=True

class CheckReport(TypedDict, total=False):
    linear_residual_rel: float
    nonlinear_vib_pct_design_plant: float
    max_vib_pct: float
    max_linear_residual: float
    passed: bool
    reference: Reference
    distance_error_m: float  # u(T) − d, m
    end_velocity: float  # u̇(T), m/s

class TauSearch(TypedDict, total=False):
    grid: float
    candidates: int
    feasible_taus: List[float]
    feasible_intervals: List[List[float]]  # [first, last] τ of each run of feasible grid points
    bracket: List[float]
    active_constraint: ActiveConstraint
    bisections: int

class StageResult(TypedDict, total=False):
    coefficients: List[float]  # monomial in t − (T − τ), s; flown as −ü_d
    basis_coefficients: List[float]  # Legendre, one more than the acceleration stage's
    max_abs_acceleration: float
    max_abs_jerk: float
    row_residual: float
    objective_value: float

class DesignResult(TypedDict, total=False):
    label: str
    status: DesignStatus
    reason: str
    smoothness: Smoothness
    objective: str
    extra_degrees: int
    coefficient_count: int
    tau: float  # s
    smallest_feasible_tau: float
    manoeuvre_time: float  # T = 2τ + t_c = τ + d/v_f, s
    cruise_time: float
    accel_distance: float  # m
    coefficients: List[float]  # monomial, t in s
    basis: str
    basis_coefficients: List[float]
    hoist: HoistDesign  # hoisting plants: what the design is made for
    deceleration: StageResult  # hoist-aware designs: the deceleration stage's own coefficients
    max_abs_acceleration: float  # m/s²
    max_abs_jerk: float  # m/s³ (interior maximum where jerk_steps)
    jerk_steps: bool  # unsmooth: ü steps at the stage ends
    acceleration_bound: str
    linear_residual: float
    row_residual: float
    metrics: Metrics
    check: CheckReport
    feasible_range: List[float]
    tau_search: TauSearch
    solver: SolverReport
    objective_value: float
    robustness: Robustness

class Widths(TypedDict, total=False):
    depth: float
    cable_length: float
    frequency: float
    hoist_end: float
    open: List[SweepParameter]

class FrontierPoint(TypedDict, total=False):
    tau: float
    status: DesignStatus
    reason: str
    manoeuvre_time: float
    basis: str
    basis_coefficients: List[float]
    max_abs_acceleration: float
    max_abs_jerk: float
    jerk_steps: bool
    vib_pct_of_torb: float
    check: EndCheck
    widths: Widths

class FrontierFamily(TypedDict):
    label: str
    smoothness: Smoothness
    objective: str
    extra_degrees: int
    feasible_intervals: List[List[float]]
    points: List[FrontierPoint]

class FrontierBaseline(TypedDict):
    label: str
    manoeuvre_time: float
    widths: Widths

class ParetoPoint(TypedDict, total=False):
    label: str
    tau: float  # a family's point; absent for a baseline
    manoeuvre_time: float
    width: float

class Pareto(TypedDict, total=False):
    depth: List[ParetoPoint]
    cable_length: List[ParetoPoint]
    frequency: List[ParetoPoint]
    hoist_end: List[ParetoPoint]

class Frontier(TypedDict):
    tolerance_pct: float
    taus: List[float]
    families: List[FrontierFamily]
    baselines: List[FrontierBaseline]
    pareto: Pareto

class ProblemResult(TypedDict, total=False):
    name: str
    psc_version: str
    plant: PlantSummary
    simulation: SimulationSummary
    torb: BaselineResult
    designs: List[DesignResult]
    baselines: List[BaselineResult]
    frontier: Frontier  # only with a `frontier` block

# --- batch and merge ------------------------------------------------------------------------

class FileStatus(TypedDict):
    file: str
    path: str
    status: FileStatusName
    designs: Optional[int]
    error: Optional[str]
    error_path: Optional[str]

class Summary(TypedDict):
    total: int
    ok: int
    bad_input: int
    simulation: int
    internal: int
    out: str
    files: List[FileStatus]
    written: List[str]

# --- arrays ---------------------------------------------------------------------------------

class Simulation(TypedDict, total=False):
    # every key always present but cable_length, which only a hoisting plant has
    t: FloatArray  # (len,), the last exactly T (or t_end)
    theta: FloatArray  # (len,)
    q: FloatArray  # (len, n)
    q_sum: FloatArray  # (len,)
    x: FloatArray  # (len, 2N)
    cable_length: FloatArray  # (len,), l(t) in m: l0 at 0, l_end from the hoist's end on

class Grid(TypedDict):
    depth_factors: FloatArray  # (m,)
    cable_factors: FloatArray  # (k,)
    vib_pct: FloatArray  # (k, m)

class MonteCarlo(TypedDict):
    samples: FloatArray  # (N, 3)
    columns: List[str]  # ['depth_factor', 'cable_factor', 'damping_ratio']
    seed: int
    vib_pct: Dict[str, FloatArray]  # command → (N,)

class Result:
    """psc.solve's result: the contract as a dict and its series as numpy arrays (samples first).

    Commands are keyed by design label; baselines as '<shaper> (shaper)'."""

    @property
    def name(self) -> str: ...
    @property
    def labels(self) -> List[str]: ...
    def to_dict(self) -> ProblemResult:
        """Exactly psc.run(problem)."""
    def to_json(self) -> str:
        """Exactly psc.run_json(problem)."""
    @property
    def coefficients(self) -> Dict[str, FloatArray]: ...
    @property
    def sweeps(self) -> Dict[str, Dict[SweepParameter, FloatArray]]:
        """command → parameter → (points, 2): [relative factor, Vib% of TORB]."""
    @property
    def grids(self) -> Dict[str, Grid]: ...
    @property
    def monte_carlo(self) -> Optional[MonteCarlo]: ...
    @property
    def frontier(self) -> Optional[Dict[str, FloatArray]]:
        """family → (points, 8), columns `frontier_columns` (NaN where a point has none)."""
    @property
    def frontier_columns(self) -> List[str]: ...
    @property
    def trajectories(self) -> Dict[str, FloatArray]:
        """label → (len, k): the rows of the `export` trajectory CSV."""
    @property
    def trajectory_columns(self) -> List[str]: ...
    def to_dataframe(self, table: Table = "designs") -> Any:
        """The table as a pandas.DataFrame (pandas needed)."""

def run(
    problem: Problem,
    *,
    threads: Optional[int] = None,
    timings: bool = False,
    out: Optional[PathArg] = None,
    progress: ProgressArg = None,
) -> ProblemResult:
    """The result contract of `psc run FILE`, parsed from the exact JSON text (see run_json)."""

def run_json(
    problem: Problem,
    *,
    threads: Optional[int] = None,
    timings: bool = False,
    out: Optional[PathArg] = None,
    progress: ProgressArg = None,
) -> str:
    """The result JSON text, byte for byte what `psc run FILE` prints."""

def solve(
    problem: Problem,
    *,
    threads: Optional[int] = None,
    timings: bool = False,
    out: Optional[PathArg] = None,
    progress: ProgressArg = None,
) -> Result:
    """run() as a psc.Result with numpy arrays."""

def batch(
    paths: Union[PathArg, Sequence[PathArg]],
    out: PathArg,
    *,
    threads: Optional[int] = None,
    shard: Union[str, Tuple[int, int], None] = None,
    timings: bool = False,
    progress: ProgressArg = None,
) -> Summary:
    """`psc batch PATH... --out DIR [--threads N] [--shard K/N]` (files and folders only)."""

def merge(shard_dirs: Union[PathArg, Sequence[PathArg]], out: PathArg, *, timings: bool = False) -> Summary:
    """`psc merge SHARD_DIR... --out DIR`."""

class Design:
    """One design as functions of time over the whole manoeuvre (zero / at rest outside [0, T])."""

    @property
    def label(self) -> str: ...
    @property
    def status(self) -> DesignStatus: ...
    @property
    def feasible(self) -> bool: ...
    @property
    def manoeuvre_time(self) -> Optional[float]: ...
    @property
    def result(self) -> DesignResult:
        """The design's entry of the result contract (without robustness)."""
    def acceleration(self, t: ArrayLike) -> FloatArray:
        """ü(t) in m/s², same shape as t; NaN where t is NaN."""
    def velocity(self, t: ArrayLike) -> FloatArray:
        """u̇(t) in m/s, same shape as t; NaN where t is NaN."""
    def position(self, t: ArrayLike) -> FloatArray:
        """u(t) − u(0) in m, same shape as t; NaN where t is NaN."""
    def simulate(
        self, dt: Optional[float] = None, nonlinear: bool = True, t_end: Optional[float] = None
    ) -> Simulation:
        """Simulation from rest on the problem's simulation plant (SI units), at rest after T to t_end
        (dt 1e-6 to 1 s, at most 1e6 outputs t_end/dt: psc.InputError otherwise); on a hoisting
        plant also 'cable_length', l(t) in m (absent on a plant that does not hoist)."""
    def sweep(self, parameter: SweepParameter, factors: ArrayLike) -> FloatArray:
        """Vib% of TORB with parameter × (1 + factor), one value per factor in (−0.95, 3]."""

def design(problem: Problem, label: str, *, result: Optional[Mapping[str, Any]] = None) -> Design:
    """One design of a problem (computed, or taken from this problem's run() result)."""

def sweep(problem: Problem, label: str, parameter: SweepParameter, factors: ArrayLike) -> FloatArray:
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
