"""From a request body to a validated case: preset or case, plus overrides; the size cap."""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import ValidationError

from railcomfort import Case, presets
from railcomfort.errors import CaseError, PresetNotFound
from railcomfort.model.case import merge_overrides

from ..store import storage
from .errors import InvalidInput, case_items, item, split_path

MAX_DEPTH = 32
"""Deepest nesting of objects and lists accepted in a case or in overrides (the case needs 4)."""


def check_depth(value: Any, where: str) -> None:
    """422 for a value nested deeper than MAX_DEPTH, checked without recursion."""
    stack: list[tuple[Any, int, tuple]] = [(value, 0, ())]
    while stack:
        node, depth, path = stack.pop()
        if depth > MAX_DEPTH:
            field = ".".join(str(p) for p in path[:6]) + ("…" if len(path) > 6 else "")
            raise InvalidInput(
                [
                    item(
                        where,
                        f"nested {depth} levels deep at {field}; at most {MAX_DEPTH} levels are allowed",
                        None,
                        ["body", where],
                    )
                ]
            )
        if isinstance(node, dict):
            stack.extend((v, depth + 1, (*path, k)) for k, v in node.items())
        elif isinstance(node, list):
            stack.extend((v, depth + 1, (*path, i)) for i, v in enumerate(node))


def _apply_overrides(data: dict[str, Any], overrides: dict[str, Any]) -> None:
    """``overrides`` merged into ``data`` by the domain's one merger; its errors as 422s in the body."""
    try:
        merge_overrides(data, overrides)
    except CaseError as exc:
        field = exc.field or "overrides"
        loc = ["body", "overrides"] if field == "overrides" else ["body", "overrides", *split_path(field)]
        raise InvalidInput([item(field, exc.message, exc.value, loc)]) from None


def resolve(case: dict[str, Any] | None, preset: str | None, overrides: dict[str, Any] | None) -> Case:
    """The validated case of a body with 'case' or 'preset' (and optional 'overrides')."""
    if case is not None and preset is not None:
        raise InvalidInput(
            [item("preset", "give either 'case' or 'preset', not both", preset, ["body", "preset"])]
        )
    if case is None and preset is None:
        raise InvalidInput(
            [
                item(
                    "case",
                    "give 'case' (a full or partial case, {} for the default) or 'preset'",
                    None,
                    ["body"],
                )
            ]
        )
    if case is not None:
        check_depth(case, "case")
    if overrides:
        check_depth(overrides, "overrides")
    if preset is not None:
        try:
            data = presets.get(preset).model_dump(mode="json")
        except PresetNotFound as exc:
            raise InvalidInput([item("preset", str(exc), preset, ["body", "preset"])]) from None
        where = "overrides"
    else:
        data = copy.deepcopy(case)
        where = "case"
    if overrides:
        _apply_overrides(data, overrides)
        where = "overrides" if preset is not None else "case"
    try:
        return Case.model_validate(data)
    except (ValidationError, CaseError) as exc:
        raise InvalidInput(case_items(exc, ["body", where])) from None


SECONDS_PER_DOF_STEP = 2.5e-8
"""Measured cost of one structural DOF for one time step in the kernel on the 2-core reference
machine (paper-example: 5 200 steps × 772 DOFs ≈ 0.1 s); used to say in seconds what a cap means."""


@dataclass(frozen=True)
class Estimate:
    """What a run will cost, estimated in O(1) from the case (nothing is built)."""

    steps: float
    dofs: float
    columns: float
    work: float  # steps × DOFs
    memory: float  # [bytes]

    @property
    def seconds(self) -> float:
        return self.work * SECONDS_PER_DOF_STEP


def estimate(case: Case) -> Estimate:
    """Time steps, structural DOFs, history columns, work and worker memory of ``case``, in O(1).

    The figures of the run come from the solver's own estimate (``railcomfort.solver.system.estimate``:
    the same geometry the run will have, in floats, so a 1e-300 s time step gives inf, never an
    OverflowError); memory is what a worker holds of the histories.
    """
    from railcomfort.solver.system import estimate as solver_estimate

    e = solver_estimate(case)
    return Estimate(
        e.steps,
        e.structural_dofs,
        e.history_columns,
        e.work,
        storage.histories_memory(e),
    )


class TooLarge(Exception):
    """413: the message and the fields that make the request large, each with what would fit."""

    def __init__(self, message: str, fields: list[dict[str, Any]]) -> None:
        super().__init__(message)
        self.message, self.fields = message, fields


def _fit(field: str, value: float, factor: float, unit: str, direction: str) -> dict[str, Any]:
    """One field of a 413: ``direction`` 'up' when a larger value makes the run smaller."""
    fits = value * factor if direction == "up" else value / factor
    word = "at least" if direction == "up" else "at most"
    return {
        "field": field,
        "value": value,
        "fits": float(f"{fits:.3g}") if math.isfinite(fits) else None,
        "message": f"{field} = {value:g} {unit}; it would fit with {word} {fits:.3g} {unit}".rstrip(),
    }


def _why(case: Case, est: Estimate, factor_steps: float, factor_dofs: float) -> list[dict[str, Any]]:
    sim, br, tr = case.simulation, case.bridge, case.track
    out = []
    if factor_steps > 1:
        out.append(_fit("simulation.time_step", sim.time_step, factor_steps, "s", "up"))
        if sim.speed * factor_steps <= 1e4:
            out.append(_fit("simulation.speed", sim.speed, factor_steps, "m/s", "up"))
        if sim.tail_time > 0:
            out.append(_fit("simulation.tail_time", sim.tail_time, factor_steps, "s", "down"))
    if factor_dofs > 1:
        out.append(_fit("bridge.spans", br.spans, factor_dofs, "", "down"))
        if tr.type != "none":
            out.append(_fit("track.elements_per_bay", tr.elements_per_bay, factor_dofs, "", "down"))
        out.append(_fit("bridge.elements_per_span", br.elements_per_span, factor_dofs, "", "down"))
    return out


def check_case(case: Case, settings: Any, what: str = "the run") -> Estimate:
    """413 (:class:`TooLarge`) when a cap is exceeded; 422 for a measured profile that does not cover
    the line. Returns the estimate. O(1) in the size of the problem: nothing is assembled."""
    est = estimate(case)
    caps = [
        (
            est.steps > settings.max_steps,
            f"{est.steps:.3g} time steps, above the limit of {settings.max_steps:.3g} (RAILCOMFORT_MAX_STEPS)",
            est.steps / settings.max_steps,
            1.0,
        ),
        (
            est.memory > settings.max_run_memory,
            f"an estimated {est.memory / 2**30:.3g} GiB of worker memory for its histories "
            f"({est.steps:.3g} steps × {est.columns:.0f} columns), above the limit of "
            f"{settings.max_run_memory / 2**30:.3g} GiB (RAILCOMFORT_MAX_RUN_MEMORY)",
            est.memory / settings.max_run_memory,
            1.0,
        ),
        (
            est.work > settings.max_problem_size,
            f"{est.steps:.3g} time steps × {est.dofs:.3g} structural DOFs = {est.work:.3g} (about "
            f"{est.seconds:.3g} s of solver time), above the limit of {settings.max_problem_size:.3g} "
            "(RAILCOMFORT_MAX_PROBLEM_SIZE)",
            est.work / settings.max_problem_size,
            est.work / settings.max_problem_size,
        ),
    ]
    for over, text, f_steps, f_dofs in caps:
        if over:
            fields = _why(case, est, f_steps, f_dofs if f_dofs > 1 and est.dofs > 200 else 1.0)
            hint = "; ".join(f["message"] for f in fields[:3])
            raise TooLarge(f"{what} is too large: {text}. {hint}", fields)
    check_profile(case)
    return est


def check_profile(case: Case) -> None:
    """422 naming ``irregularity.profile.x`` when a measured profile does not cover what the run needs
    (the same check the solver makes, done at the door)."""
    irr = case.irregularity
    if irr.spectrum != "measured" or irr.profile is None:
        return
    from railcomfort.errors import RailcomfortError
    from railcomfort.irregularity.measured import check_measured

    needed = (case.bridge_start, case.bridge_end) if irr.extent == "bridge" else (0.0, case.line_length)
    try:
        check_measured(np.asarray(irr.profile.x, float), np.asarray(irr.profile.r, float), needed)
    except (CaseError, RailcomfortError) as exc:
        raise InvalidInput(case_items(exc, ["body", "case"])) from None
