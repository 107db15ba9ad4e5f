"""The solver: Newmark-β time stepping of the coupled vehicle–track–bridge system.

``simulate(case)`` builds the system (``system.py``), runs the numba kernel (``kernels.py``
through the typed wrapper ``newmark.py``) and post-processes the histories into a
:class:`~railcomfort.solver.result.Result` (``result.py``).
"""

from __future__ import annotations

import time

from ..model.case import Case
from .batch import MIN_BATCH, finish, simulate_many
from .newmark import SolveControl, integrate
from .result import Result
from .system import build_system, problem_size

__all__ = ["Result", "SolveControl", "problem_size", "simulate", "simulate_many", "warm_up"]


def simulate(case: Case | dict, *, control: SolveControl | None = None) -> Result:
    """Run one case.

    Parameters
    ----------
    case : Case or dict
        The case (a dict is validated first: unknown fields and impossible values raise
        ``pydantic.ValidationError``).
    control : SolveControl, optional
        Shared progress/cancel flags; another thread may read ``control.progress`` and call
        ``control.cancel()`` while the kernel runs.

    Returns
    -------
    Result
        ``status`` ``"succeeded"``, or ``"failed"`` with a message if the integration went
        non-finite. Raises :class:`~railcomfort.errors.SolveCancelled` when cancelled.
    """
    t0 = time.perf_counter()
    if not isinstance(case, Case):
        case = Case.model_validate(case)
    warnings = case.warnings()
    system = build_system(case)
    return finish(system, integrate(system, control), warnings, started=t0)


def warm_up() -> None:
    """Compile (or load from the on-disk cache) every kernel by running tiny cases: a run alone
    and a lockstep batch of the fewest runs that make one, on random profiles (the lead-in, the
    profile's series and a retired slot's clearing), so that no run compiles or loads one later
    (tests/solver/test_solver_warm_up.py)."""
    from ..presets import get

    case = get("moving-force-benchmark")
    case.bridge.elements_per_span = 4
    simulate(case)
    small = get("paper-example")
    spectrum = small.irregularity.spectrum
    small.irregularity.spectrum = "none"
    small.track.approach_length = small.track.exit_length = 24.0
    small.bridge.span_length = 4.0
    small.simulation.time_step = 2e-3
    simulate(small)
    rough = []
    for seed in range(1, MIN_BATCH + 1):
        one = small.model_copy(deep=True)
        one.irregularity.spectrum, one.irregularity.seed = spectrum, seed
        one.irregularity.abruptness.depth = 0.0005  # placed at the profile's peak: the search
        rough.append(one)
    simulate_many(rough, histories=False)
