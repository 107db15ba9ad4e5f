"""The result of one run: histories and the summary (names of docs/interfaces.md)."""

from __future__ import annotations

import csv
import io
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse.linalg as spla

from .. import comfort
from ..codes.checks import checks as codes_checks
from ..model.case import Case
from .cache import cached
from .newmark import Raw
from .system import System


@dataclass
class Result:
    """One run. ``status`` is ``"succeeded"`` or ``"failed"`` (numerical failure, with ``message``)."""

    case: Case
    summary: dict
    histories: dict[str, np.ndarray]
    warnings: list[str] = field(default_factory=list)
    status: str = "succeeded"
    message: str = ""

    def histories_csv(self) -> str:
        buf = io.StringIO()
        self.write_csv(buf)
        return buf.getvalue()

    def write_csv(self, fh) -> None:
        """The histories as CSV, SI values, the unit in every header (``contact_force_1 [N]``)."""
        names = list(self.histories)
        w = csv.writer(fh, lineterminator="\n")
        w.writerow([f"{n} [{history_unit(n)}]" for n in names])
        cols = [self.histories[n] for n in names]
        for row in zip(*cols):
            w.writerow([repr(float(v)) for v in row])

    def save(self, directory: str | Path) -> None:
        """Write ``case.json``, ``summary.json`` and ``histories.csv`` into ``directory``."""
        import json

        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        (d / "case.json").write_text(self.case.model_dump_json(indent=2))
        (d / "summary.json").write_text(json.dumps(self.summary, indent=2))
        with open(d / "histories.csv", "w", newline="") as fh:
            self.write_csv(fh)


_UNIT_BY_SUFFIX = (
    ("_displacement", "m"),
    ("_velocity", "m/s"),
    ("_acceleration", "m/s²"),
)
_UNIT_BY_PREFIX = (
    ("contact_force_", "N"),
    ("contact_state_", "-"),
    ("rail_displacement_", "m"),
    ("irregularity_", "m"),
    ("bridge_midspan_displacement_", "m"),
    ("bridge_midspan_acceleration_", "m/s²"),
)


def history_unit(name: str) -> str:
    """The SI unit of a history column (``"contact_force_1"`` → ``"N"``); pitch DOFs are not histories."""
    base = name.rpartition(".")[2]  # car<k>. prefix of a train
    if base == "time":
        return "s"
    if base == "position":
        return "m"
    for prefix, unit in _UNIT_BY_PREFIX:
        if base.startswith(prefix):
            return unit
    for suffix, unit in _UNIT_BY_SUFFIX:
        if base.endswith(suffix):
            return unit
    raise KeyError(f"no unit known for history column {name!r}")


def _windows(system: System, n: int) -> list[np.ndarray]:
    """Per car: boolean mask of the evaluation window over the n recorded samples."""
    case, ve = system.case, system.vehicle
    ev = case.evaluation
    t = np.arange(n) * system.dt
    if ev.window == "all":
        return [np.ones(n, bool) for _ in ve.car_prefixes]
    if ev.window == "custom":
        ref = system.ref_x0 + system.speed * t
        mask = (ref >= ev.window_start) & (ref <= ev.window_end)
        return [mask if mask.sum() >= 2 else np.ones(n, bool) for _ in ve.car_prefixes]
    margin = ev.margin if ev.window == "bridge_margin" else 0.0
    out = []
    for k in range(len(ve.car_prefixes)):
        sel = ve.car_of_contact == k
        front = system.contact_x0[sel].max() + system.speed * t
        rear = system.contact_x0[sel].min() + system.speed * t
        mask = (front >= case.bridge_start - margin) & (rear <= case.bridge_end + margin)
        out.append(mask if mask.sum() >= 2 else np.ones(n, bool))
    return out


def _loss_events(
    system: System, force: np.ndarray, state: np.ndarray, t: np.ndarray, names: list[str]
) -> list:
    events = []
    x0, v = system.contact_x0, system.speed
    for i in range(force.shape[1]):
        s = state[:, i]
        if system.vehicle.contact_dof[i] < 0:
            continue
        change = np.diff(s.astype(np.int8))
        starts = np.flatnonzero(change == -1) + 1
        ends = np.flatnonzero(change == 1) + 1
        for a in starts:
            later = ends[ends > a]
            e = int(later[0]) if later.size else None
            peak = None
            if e is not None:
                j = e
                while j + 1 < len(s) and s[j + 1] and force[j + 1, i] >= force[j, i]:
                    j += 1
                peak = float(force[j, i])
            events.append(
                {
                    "wheel": i + 1,
                    "wheel_name": names[i],
                    "start_time": float(t[a]),
                    "end_time": None if e is None else float(t[e]),
                    "start_position": float(x0[i] + v * t[a]),
                    "end_position": None if e is None else float(x0[i] + v * t[e]),
                    "duration": None if e is None else float(t[e] - t[a]),
                    "landed": e is not None,
                    "landing_peak_force": peak,
                }
            )
    events.sort(key=lambda ev: (ev["start_time"], ev["wheel"]))
    return events


def _static_midspan(system: System, n: int) -> np.ndarray:
    """Quasi-static midspan deflection under the static wheel loads (influence lines), (n, spans)."""
    st = system.structure

    def flexibility() -> np.ndarray:
        """K⁻¹·e_mid per span; by reciprocity N(x)ᵀ·c is the midspan influence line."""
        lu = spla.splu(st.stiffness.tocsc())
        e = np.zeros((st.ndof, len(st.midspan_dof)))
        e[st.midspan_dof, np.arange(len(st.midspan_dof))] = 1.0
        return lu.solve(e)

    def deflections() -> np.ndarray:
        cols = cached(st, "midspan_flexibility", None, flexibility)
        xs = system.contact_x0[None, :] + system.speed * (np.arange(n) * system.dt)[:, None]
        idx, shp = st.shape_at(xs.ravel())
        out = np.zeros((n, len(st.midspan_dof)))
        for k in range(len(st.midspan_dof)):
            infl = np.einsum("ij,ij->i", shp, cols[:, k][idx]).reshape(xs.shape)
            out[:, k] = infl @ system.static_force
        out.setflags(write=False)
        return out

    # the same for every realisation, depth and placement at one speed
    key = (
        system.contact_x0.tobytes(),
        float(system.speed),
        float(system.dt),
        n,
        system.static_force.tobytes(),
    )
    return cached(st, "static_midspan", key, deflections)


def _block_warnings(duration: float, window: str) -> list[str]:
    """One line for every block length the window is too short for (those indices are null)."""
    short: dict[float, list[str]] = {}
    for name, block in comfort.block_seconds().items():
        if duration < block:
            short.setdefault(block, []).append(name)
    return [
        f"the evaluation window '{window}' lasts {duration:.2f} s, shorter than the {block:g} s blocks of "
        f"{', '.join(names)}: they are not reported (null); a 'bridge_margin' or 'custom' window of "
        f"{block:g} s or more gives them"
        for block, names in sorted(short.items())
    ]


def _span(mask: np.ndarray) -> slice | np.ndarray:
    """A boolean mask as the slice it is when its True entries are contiguous (else the mask)."""
    idx = np.flatnonzero(mask)
    if idx.size and idx[-1] - idx[0] + 1 == idx.size:
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return mask


def _seats(system: System, prefix: str = "") -> tuple[np.ndarray, np.ndarray] | None:
    """The ``carriage_points`` seats along the body of the car whose names start with ``prefix``:
    their positions s [m] and their vectors over the vehicle DOFs (DOFs, seats), or None (no car
    body or no passengers). Seat j is the rigid body at s_j plus the passengers' own motion
    interpolated linearly between the groups (constant beyond the outermost ones)."""
    case, ve = system.case, system.vehicle
    groups = case.passengers.groups
    if case.vehicle.type != "car" or not groups:
        return None
    half = case.vehicle.car_length / 2
    s = np.linspace(-half, half, case.evaluation.carriage_points)
    body = np.zeros((ve.ndof, 2))  # bounce z and pitch φ: the rigid body at x moves z − x·φ
    body[ve.dof_names.index(f"{prefix}car_body_bounce"), 0] = 1.0
    body[ve.dof_names.index(f"{prefix}car_body_pitch"), 1] = 1.0
    sg = np.array([g.position for g in groups])
    order = np.argsort(sg)
    # a group's own motion: its passenger less the rigid body under it
    own = np.column_stack(
        [ve.locations[f"{prefix}passenger_{groups[g].name}"] - body[:, 0] + sg[g] * body[:, 1] for g in order]
    )
    eye = np.eye(len(groups))
    w = np.array([np.interp(s, sg[order], eye[g]) for g in range(len(groups))])  # (groups, seats)
    return s, body @ np.vstack([np.ones_like(s), -s]) + own @ w


def _window(records: np.ndarray, which, span: slice | np.ndarray) -> np.ndarray:
    """The window ``span`` (a slice or a mask of samples) of the records ``which`` of ``records``
    (one record per row): a column-major (samples, records) block, as the comfort block keeps
    it, gathered in one copy."""
    rows = records[which, span] if isinstance(span, slice) else records[np.ix_(which, np.flatnonzero(span))]
    return rows.T


def _location_vectors(system: System) -> np.ndarray:
    """The vehicle's locations' vectors c (motion cᵀq), one row per location in the order of
    ``vehicle.locations``."""
    ve = system.vehicle
    return np.array(list(ve.locations.values()), dtype=float).reshape(len(ve.locations), ve.ndof)


def _motion(system: System, raw: Raw, n: int) -> dict[str, np.ndarray]:
    """Every location's displacement (from its static position), velocity and acceleration, one
    row per location in the order of ``vehicle.locations``: the locations' vectors times the DOF
    records, one product per quantity (the kernel records one step per row; a one-DOF
    location's row is that DOF's record, bit for bit)."""
    c = _location_vectors(system)
    records = {"displacement": raw.uv[:n] - system.uv_ref, "velocity": raw.vv[:n], "acceleration": raw.av[:n]}
    return {quantity: c @ q.T for quantity, q in records.items()}


def _located(
    c: np.ndarray, records: np.ndarray, span: slice | np.ndarray, reference: np.ndarray | None = None
) -> np.ndarray:
    """The motion of the locations with vectors ``c`` (one row each) over the window ``span`` of
    the DOF ``records`` (one step per row; less ``reference``, the static state, for
    displacements): a column-major (samples, locations) block, as the comfort block keeps it.
    The same product as :func:`_motion`'s over the window's rows only, without forming every
    location over the whole run: a one-DOF location's values are its history's there, bit for
    bit; a combination of DOFs (a car body's end) may differ from its history by an ulp (the
    linear algebra library may sum in another order for another number of rows; tested)."""
    rows = records[span] if reference is None else records[span] - reference
    return (c @ rows.T).T


def _car_of(system: System, name: str) -> int:
    """The car (0 the first) a location belongs to, from its name's prefix."""
    return 0 if "." not in name else system.vehicle.car_prefixes.index(name.split(".")[0] + ".")


COMFORT_ROLES = ("car_body", "passenger")
"""The vehicle locations whose comfort is rated (``VehicleModel.roles``)."""


def _comfort(system: System, raw: Raw, n: int, masks: list[np.ndarray]) -> tuple[dict[str, dict], list[dict]]:
    """Every car-body and passenger location's comfort summary over its car's window, and every
    car's carriage profile (``{"car": k, ...}``, k = 1 the first car).

    A car's rated locations and its seats are all combinations of a few DOFs (its body's bounce
    and pitch, its passengers): their spectra and weighted histories come from those DOFs'
    records, one FFT each, shared by the locations and the seats (``evaluate_many``'s basis)."""
    ve, case = system.vehicle, system.case
    names = list(ve.locations)
    vectors = _location_vectors(system)
    method = case.evaluation.sperling_method
    found: dict[str, dict] = {}
    carriages = []
    for k, prefix in enumerate(ve.car_prefixes):
        rated = [
            i
            for i, name in enumerate(names)
            if ve.roles.get(name) in COMFORT_ROLES and _car_of(system, name) == k
        ]
        seats = _seats(system, prefix)
        if not rated and seats is None:
            continue
        reads = np.any(vectors[rated] != 0, axis=0)
        if seats is not None:
            reads |= np.any(seats[1] != 0, axis=1)
        dofs = np.flatnonzero(reads)
        span = _span(masks[k])
        basis = comfort.Signals(_window(raw.av[:n].T, dofs, span), system.dt)
        if rated:
            c = vectors[rated]
            values = comfort.evaluate_many(
                _located(c, raw.av[:n], span),
                system.dt,
                displacement=_located(c, raw.uv[:n], span, system.uv_ref),
                sperling_method=method,
                basis=(basis, c[:, dofs].T),
            )
            found.update(zip((names[i] for i in rated), values))
        if seats is not None:
            s, c = seats[0], seats[1][dofs]
            # the registry says which indices go along the carriage
            carriage_names = comfort.carriage_indices()
            seat_values = comfort.evaluate_many(
                (c.T @ basis.acceleration.T).T, system.dt, names=carriage_names, sperling_method=method,
                ratings=False, basis=(basis, c),
            )  # fmt: skip
            profile = {name: [v[name] for v in seat_values] for name in carriage_names}
            wz = profile["sperling"]
            worst = int(np.argmax(wz))
            carriages.append(
                {
                    "car": k + 1,
                    "positions": [float(v) for v in s],
                    **profile,
                    "sperling_method": method,
                    "worst_position": float(s[worst]),
                    "worst_sperling": wz[worst],
                }
            )
    return {name: found[name] for name in names if name in found}, carriages


def _histories(system: System, raw: Raw, n: int, motion: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The run's named histories (docs/interfaces.md); ``motion`` from :func:`_motion`."""
    ve = system.vehicle
    t = np.arange(n) * system.dt
    h: dict[str, np.ndarray] = {"time": t, "position": system.ref_x0 + system.speed * t}
    for j, name in enumerate(ve.locations):
        for quantity in ("displacement", "velocity", "acceleration"):
            h[f"{name}_{quantity}"] = motion[quantity][j]
    for i, cname in enumerate(ve.contact_names):
        pre, _, num = cname.rpartition(".")
        pre = pre + "." if pre else ""
        h[f"{pre}contact_force_{num}"] = raw.contact_force[:n, i]
        h[f"{pre}contact_state_{num}"] = raw.contact_state[:n, i].astype(float)
        h[f"{pre}rail_displacement_{num}"] = raw.rail[:n, i]
        h[f"{pre}irregularity_{num}"] = system.irregularity[:n, i]
    return {**h, **_bridge_histories(system, raw, n)}


def _bridge_histories(system: System, raw: Raw, n: int) -> dict[str, np.ndarray]:
    """Each span's midspan displacement and acceleration (all that the checks read of a run's
    histories, with the time)."""
    h = {}
    for k in range(len(system.structure.midspan_dof)):
        h[f"bridge_midspan_displacement_{k + 1}"] = raw.mid_u[:n, k]
        h[f"bridge_midspan_acceleration_{k + 1}"] = raw.mid_a[:n, k]
    return h


def _contact_summary(system: System, raw: Raw, t: np.ndarray) -> dict:
    """Wheel forces against their static values, separations and loss events."""
    n = t.size
    names = system.vehicle.contact_names
    force, state = raw.contact_force[:n], raw.contact_state[:n]
    # per wheel along its own row (a reduction down the columns of the (steps, wheels) record
    # strides through memory, several times slower)
    by_wheel = np.ascontiguousarray(force.T)
    low, high = by_wheel.min(axis=1), by_wheel.max(axis=1)
    springs = system.vehicle.contact_dof >= 0
    p0 = system.static_force
    unloading = np.where(springs, (p0 - low) / np.where(p0 > 0, p0, 1.0), 0.0)
    return {
        "wheels": names,
        "loss_events": _loss_events(system, force, state, t, names),
        "static_force": [float(v) for v in p0],
        "min_force": [float(v) for v in low],
        "max_force": [float(v) for v in high],
        "unloading_ratio": [float(v) for v in unloading],
        "max_unloading_ratio": float(unloading.max()) if unloading.size else 0.0,
        "separated_steps": [int(v) for v in np.count_nonzero(np.ascontiguousarray(state.T) == 0, axis=1)],
    }


def _bridge_summary(system: System, raw: Raw, n: int) -> dict:
    """Midspan peaks per span, dynamic and quasi-static, and their ratio."""
    dyn = np.abs(raw.mid_u[:n]).max(axis=0)
    stat = np.abs(_static_midspan(system, n)).max(axis=0)
    return {
        "max_midspan_displacement": [float(v) for v in dyn],
        "max_midspan_acceleration": [float(v) for v in np.abs(raw.mid_a[:n]).max(axis=0)],
        "max_static_midspan_displacement": [float(v) for v in stat],
        "dynamic_amplification": [float(a / b) if b > 0 else None for a, b in zip(dyn, stat)],
    }


def build_result(
    system: System, raw: Raw, warnings: list[str], started: float, histories: bool = True
) -> Result:
    """Histories and summary of a finished integration; ``started`` is the run's ``perf_counter()``
    start. ``histories=False``: the summary only (the same), the Result's histories empty, and
    the histories that the summary does not read never formed (velocities, contact records, the
    locations' motion outside the rated locations' windows)."""
    case, ve, st = system.case, system.vehicle, system.structure
    n = raw.steps_done + 1
    dt = system.dt
    if histories:
        h = _histories(system, raw, n, _motion(system, raw, n))
    else:
        h = {"time": np.arange(n) * dt, **_bridge_histories(system, raw, n)}
    t = h["time"]
    masks = _windows(system, n)
    window_seconds = float(masks[0].sum()) * dt  # record length N·dt: its first spectral line is 1/(N·dt)
    warnings = [
        *warnings,
        *comfort.short_record_warnings(window_seconds, case.evaluation.window),
        *_block_warnings(window_seconds, case.evaluation.window),
    ]
    locations, carriages = _comfort(system, raw, n, masks)
    summary = {
        "status": "succeeded",
        "locations": locations,
        "worst_location": comfort.worst_location(locations, "sperling") if locations else None,
        "worst_location_by_acceleration": (
            comfort.worst_location(locations, "max_abs_acceleration") if locations else None
        ),
        "evaluation": {
            "window": case.evaluation.window,
            "start_time": float(t[masks[0]][0]),
            "end_time": float(t[masks[0]][-1]),
            "duration": window_seconds,
            "sperling_method": case.evaluation.sperling_method,
        },
        "contact": _contact_summary(system, raw, t),
        "bridge": _bridge_summary(system, raw, n),
        # the first car's profile, computed once (also the first of "carriages")
        "carriage": ({k: v for k, v in carriages[0].items() if k != "car"} if carriages else None),
        "carriages": carriages,
        "cost": {
            "steps": int(raw.steps_done),
            "time_step": dt,
            "contact_iterations": raw.contact_iterations,
            "max_contact_iterations_in_a_step": raw.max_iterations,
            "unconverged_contact_steps": raw.chatter_steps,
            "column_solves": raw.column_solves,
            "structural_dofs": int(st.ndof),
            "vehicle_dofs": int(ve.ndof),
            "bandwidth": raw.bandwidth,
            "kernel_seconds": raw.wall_seconds,
            "wall_seconds": None,  # set last, so that it covers this post-processing too
        },
        "warnings": warnings,
    }
    # EN 1990 A2 / EN 1991-2 checks of the run (deck acceleration, b_v, deflection, dynamic amplification)
    summary["checks"] = codes_checks(case, summary, h, dt)
    summary["cost"]["wall_seconds"] = time.perf_counter() - started
    return Result(case=case, summary=summary, histories=h if histories else {}, warnings=warnings)
