"""From a case to the arrays the kernel needs: vehicle, structure, start geometry, irregularity
under each wheel at each step, and the static equilibrium the run starts from."""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SolverError
from ..irregularity import sampler
from ..model.case import Case
from ..model.contact import ContactLaw, HertzContact, LinearContact, hertz_constant
from ..model.structure import StructureModel, build_structure
from ..model.vehicle import VehicleModel, build_vehicle
from .cache import PROCESS, cached

START_MARGIN = 1.0
"""The front wheel starts this far before the bridge (or the evaluation window), the rear one ends
this far after it [m]."""


@dataclass
class System:
    case: Case
    vehicle: VehicleModel
    structure: StructureModel
    dt: float
    nsteps: int
    speed: float
    ref_x0: float  # reference point at t = 0 [m]
    contact_x0: np.ndarray  # contact points at t = 0 [m]
    travel_steps: int  # steps until the last wheel is off the bridge (before the tail)
    irregularity: np.ndarray  # (nsteps+1, nc) r under each contact point [m]
    hertz: bool  # the kernel's contact-law switch (the law: ``contact_law``)
    hertz_g: float
    us0: np.ndarray  # static structure state at the start [m, rad]
    uv0: np.ndarray  # vehicle displacements at the start [m, rad] (static, or the end of the lead-in)
    uv_ref: np.ndarray  # static vehicle state on the smooth track: displacement reference
    p0: np.ndarray  # contact forces at the start [N]
    contact_law: ContactLaw | None = None  # the car's wheel–rail law (None: the vehicle's own springs)
    p_static: np.ndarray | None = None  # static contact forces on the smooth track [N] (None: p0)
    vv0: np.ndarray | None = None  # vehicle velocities at the start [m/s, rad/s] (None: at rest)
    av0: np.ndarray | None = None  # vehicle accelerations at the start [m/s², rad/s²] (None: at rest)

    @property
    def static_force(self) -> np.ndarray:
        """Static contact forces [N]: the wheel loads of the vehicle at rest on the smooth track."""
        return self.p0 if self.p_static is None else self.p_static

    @property
    def time(self) -> np.ndarray:
        return np.arange(self.nsteps + 1) * self.dt

    def contact_positions(self) -> np.ndarray:
        """(nsteps+1, nc) positions of the contact points [m]."""
        return self.contact_x0[None, :] + self.speed * self.time[:, None]


def _travel(case: Case, offsets) -> tuple[float, float]:
    """Reference-point positions where the coupled run starts and where its travel ends [m]."""
    ev = case.evaluation
    before = after = ev.margin if ev.window == "bridge_margin" else 0.0
    ref0 = case.bridge_start - START_MARGIN - before - max(offsets)
    ref_end = case.bridge_end + START_MARGIN + after - min(offsets)
    if ev.window == "custom":
        ref0 = min(ref0, float(ev.window_start) - START_MARGIN)  # type: ignore[arg-type]
        ref_end = max(ref_end, float(ev.window_end) + START_MARGIN)  # type: ignore[arg-type]
    return ref0, ref_end


def _geometry(case: Case, offsets: np.ndarray) -> tuple[float, int, int, float]:
    v, dt = case.simulation.speed, case.simulation.time_step
    ref0, ref_end = _travel(case, offsets)
    travel = (ref_end - ref0) / v
    travel_steps = int(math.ceil(travel / dt - 1e-9))
    nsteps = travel_steps + int(math.ceil(case.simulation.tail_time / dt - 1e-9))
    line_end = ref0 + offsets.max() + v * nsteps * dt + 2.0
    return ref0, travel_steps, nsteps, line_end


@dataclass(frozen=True)
class Estimate:
    """What a run will be, estimated in O(1) from the case: nothing is built (floats: never overflows)."""

    steps: float  # coupled time steps [-]
    lead_in_steps: float  # steps of the vehicle-only lead-in [-]
    structural_dofs: float  # an upper estimate of the assembled structure's DOFs [-]
    vehicle_dofs: float  # [-]
    contacts: float  # contact points [-]
    history_columns: float  # columns of the result's histories [-]

    @property
    def work(self) -> float:
        """steps × structural DOFs [-], what the time loop's cost is proportional to."""
        return self.steps * self.structural_dofs


def estimate(case: Case) -> Estimate:
    """Steps, DOFs and history columns of ``case`` without building anything.

    The DOF count is an upper estimate of the assembled structure's (rail beam over the whole
    line, girders, slab units), within a few per cent for the presets; the step count is exact
    up to rounding (:func:`problem_size` builds the structure and gives the exact figures).
    """
    sim, tr, br, veh = case.simulation, case.track, case.bridge, case.vehicle
    offsets = veh.contact_offsets()
    v, dt = np.float64(sim.speed), np.float64(sim.time_step)
    with np.errstate(all="ignore"):  # numpy floats: x/0 is inf, never an exception
        ref0, ref_end = _travel(case, offsets)
        steps = float(np.ceil(np.float64(ref_end - ref0) / v / dt) + np.ceil(np.float64(sim.tail_time) / dt))
        line_end = max(case.line_length, ref0 + max(offsets) + float(v * steps * dt) + 2.0)
        spans, span = float(br.spans), float(br.span_length)
        fs = float(tr.fastener.spacing)
        dofs = 2.0 * spans * (br.elements_per_span + 1)
        if tr.type != "none":
            dofs += 2.0 * (np.ceil(line_end / fs) * tr.elements_per_bay + 1)
        if tr.type == "double_layer":
            dofs += 4.0 * spans * max(1.0, round(span / tr.slab.unit_length))
        elif tr.type == "rail_on_fasteners":
            dofs += 2.0 * spans * span / fs
        contacts = float(len(offsets))
        if veh.type == "car":
            vehicle_dofs = veh.cars * (10.0 + len(case.passengers.groups))
            locations = veh.cars * (9.0 + len(case.passengers.groups))
        elif veh.type == "sprung_mass":
            vehicle_dofs = locations = 1.0
        else:
            vehicle_dofs = locations = 0.0
        lead = float(np.ceil(np.float64(sim.lead_in_time) / dt)) if vehicle_dofs else 0.0
        columns = 2.0 + 3.0 * locations + 4.0 * contacts + 2.0 * spans
    return Estimate(steps, lead, float(dofs), vehicle_dofs, contacts, columns)


def problem_size(case: Case) -> tuple[int, int]:
    """(time steps, structural DOFs) of a case, without solving it."""
    offsets = np.asarray(case.vehicle.contact_offsets())
    _, _, nsteps, line_end = _geometry(case, offsets)
    structure = build_structure(case, line_end=line_end)
    return nsteps, structure.ndof


class _Statics:
    """The static problem of a vehicle on a structure, contact points at x over irregularity r:
    the coupled stiffness for given contact tangents, the load vector, the contact compressions."""

    def __init__(
        self, vehicle: VehicleModel, structure: StructureModel, x: np.ndarray, r: np.ndarray
    ) -> None:
        self.vehicle, self.r = vehicle, r
        self.n = n = structure.ndof
        self.idx, self.shp = structure.shape_at(x)
        self.springs = np.flatnonzero(vehicle.contact_dof >= 0)
        self.f = np.zeros(n + vehicle.ndof)
        for i in np.flatnonzero(vehicle.contact_dof < 0):
            np.add.at(self.f, self.idx[i], self.shp[i] * vehicle.contact_force[i])
        self.f[n:] += vehicle.gravity
        self.base = sp.block_diag([structure.stiffness, sp.csr_matrix(vehicle.stiffness)], format="csr")

    def coupling(self, kt: np.ndarray) -> sp.spmatrix:
        """K of structure + vehicle with each spring contact's tangent kt between wheel and rail."""
        n, idx, shp, wheel = self.n, self.idx, self.shp, self.vehicle.contact_dof
        rows, cols, vals = [], [], []
        for a, i in enumerate(self.springs):
            # elongation δ = u_v[w] − Nᵀ u_s − r  ->  k·a·aᵀ with a = (−N on idx, +1 on w)
            dofs = np.concatenate([idx[i], [n + wheel[i]]])
            coef = np.concatenate([-shp[i], [1.0]])
            rr, cc = np.meshgrid(dofs, dofs, indexing="ij")
            rows.append(rr.ravel())
            cols.append(cc.ravel())
            vals.append((kt[a] * np.outer(coef, coef)).ravel())
        if not rows:
            return self.base
        size = self.base.shape
        extra = sp.coo_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=size
        )
        return (self.base + extra).tocsc()

    def compression(self, u: np.ndarray) -> np.ndarray:
        """δ of every spring contact for the state u = (u_s, u_v) [m]."""
        us, uv = u[: self.n], u[self.n :]
        wheel = self.vehicle.contact_dof
        return np.array([uv[wheel[i]] - self.shp[i] @ us[self.idx[i]] - self.r[i] for i in self.springs])

    def rhs(self, kt: np.ndarray, offset: np.ndarray) -> np.ndarray:
        """Load vector of p = kt·δ + offset with δ's constant part −r moved to the right-hand side."""
        rhs = self.f.copy()
        for a, i in enumerate(self.springs):
            c = kt[a] * (-self.r[i]) + offset[a]  # p = kt(δ_lin − r) + offset, δ_lin the linear part
            np.add.at(rhs, self.idx[i], self.shp[i] * c)
            rhs[self.n + self.vehicle.contact_dof[i]] -= c
        return rhs


def _static(
    vehicle: VehicleModel, structure: StructureModel, x: np.ndarray, r: np.ndarray, law: ContactLaw | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Static equilibrium of vehicle on structure with contact points at x over irregularity r.

    ``law``: a nonlinear wheel–rail law, solved by Newton on its tangent; None or linear: the
    vehicle's linear contact springs.
    """
    nonlinear = law is not None and not isinstance(law, LinearContact)
    pb = _Statics(vehicle, structure, x, r)
    springs, n = pb.springs, pb.n
    ks = vehicle.contact_stiffness[springs].astype(float)
    if nonlinear:
        weight = vehicle.gravity.sum() / max(len(springs), 1)
        ks = np.full(len(springs), float(law.tangent(law.compression(weight))))
    u = spla.spsolve(pb.coupling(ks), pb.rhs(ks, np.zeros(len(springs))))
    if nonlinear:
        for _ in range(50):
            d = pb.compression(u)
            if np.any(d <= 0):
                raise SolverError("a wheel lifts off the rail at rest: the static equilibrium has no contact")
            p = law.force(d)
            kt = law.tangent(d)
            # linearise p ≈ p(d) + kt·(δ − d)  ->  offset = p − kt·d
            un = spla.spsolve(pb.coupling(kt), pb.rhs(kt, p - kt * d))
            if np.max(np.abs(un - u)) < 1e-14 + 1e-10 * np.max(np.abs(un)):
                u = un
                break
            u = un
    d = pb.compression(u)
    p = np.array(vehicle.contact_force, dtype=float)
    if len(springs):
        ps = law.force(d) if nonlinear else ks * d
        if np.any(ps <= 0):
            raise SolverError("a wheel lifts off the rail at rest: the static equilibrium has no contact")
        p[springs] = ps
    return u[:n], u[n:], p


KERNEL_LAWS = {LinearContact.code: "linear", HertzContact.code: "hertz"}
"""The contact-law codes the time-stepping kernel has a branch for (``kernels._contact_solve``)."""


def _kernel_law(law: ContactLaw | None, case: Case) -> tuple[bool, float]:
    """The kernel's law switch and Hertz constant for ``law``, by the law's code: a law without a
    kernel branch is refused here rather than run as another law."""
    if law is not None and KERNEL_LAWS.get(law.code) != law.name:
        raise SolverError(
            f"vehicle.contact.model {law.name!r} (code {law.code}) has no branch in the time-stepping kernel; "
            f"it has {', '.join(f'{n!r} (code {c})' for c, n in KERNEL_LAWS.items())}"
        )
    hertz = law is not None and law.code == HertzContact.code
    return hertz, (law.g if hertz else hertz_constant(case.vehicle.contact.wheel_radius))


def _vehicle_key(case: Case) -> tuple[str, str]:
    """What identifies a run's vehicle in the solver's cache keys: its vehicle and passengers."""
    return case.vehicle.model_dump_json(), case.passengers.model_dump_json()


def _static_cached(case, vehicle, structure, x0, r0, law):
    """The static state, cached on the structure: a sweep starts every point from the same rest state."""
    key = (*_vehicle_key(case), x0.tobytes(), r0.tobytes())
    hit = cached(structure, "static", key, lambda: _static(vehicle, structure, x0, r0, law))
    return tuple(a.copy() for a in hit)


def lead_in_steps(case: Case) -> int:
    """Steps of the vehicle's lead-in (:mod:`railcomfort.solver.leadin`) [-]."""
    return int(math.ceil(case.simulation.lead_in_time / case.simulation.time_step - 1e-9))


def _vehicle(case: Case) -> VehicleModel:
    """The case's vehicle, built once per vehicle and passengers in this process and shared by
    the runs of a sweep: its arrays are read-only (building it took 0.2 ms of a run's 1.2 ms build)."""

    def build() -> VehicleModel:
        vehicle = build_vehicle(case)
        arrays = [value for value in vars(vehicle).values() if isinstance(value, np.ndarray)]
        for array in [*arrays, *vehicle.locations.values()]:
            array.setflags(write=False)
        return vehicle

    return cached(PROCESS, "vehicle", _vehicle_key(case), build)


def build_system(case: Case) -> System:
    vehicle = _vehicle(case)
    offsets = vehicle.contact_offset
    ref0, travel_steps, nsteps, line_end = _geometry(case, offsets)
    structure = build_structure(case, line_end=line_end)
    dt, v = case.simulation.time_step, case.simulation.speed
    x0 = ref0 + offsets
    nlead = lead_in_steps(case) if vehicle.ndof else 0
    t = np.arange(-nlead, nsteps + 1) * dt
    xs = x0[None, :] + v * t[:, None]
    r_all = sampler(case)(xs.ravel()).reshape(xs.shape)
    r = r_all[nlead:]
    law = case.vehicle.contact.law() if case.vehicle.type == "car" else None
    hertz, g = _kernel_law(law, case)
    vv0 = av0 = p_static = None
    if nlead and np.any(r_all[: nlead + 1] != 0.0):
        # start from the state the lead-in leaves: the vehicle has run over the profile before
        us0, uv_ref, p_ref = _static_cached(case, vehicle, structure, x0, np.zeros_like(r[0]), law)
        p_static = p_ref
        uv0, vv0, av0, p0 = _lead_in_cached(
            case, vehicle, structure, x0, us0, uv_ref, p_ref, r_all[: nlead + 1], law
        )
    else:
        us0, uv0, p0 = _static_cached(case, vehicle, structure, x0, r[0], law)
        if np.any(r[0] != 0):
            _, uv_ref, _ = _static_cached(case, vehicle, structure, x0, np.zeros_like(r[0]), law)
        else:
            uv_ref = uv0.copy()
    return System(
        case=case,
        vehicle=vehicle,
        structure=structure,
        dt=dt,
        nsteps=nsteps,
        speed=v,
        ref_x0=ref0,
        contact_x0=x0,
        travel_steps=travel_steps,
        irregularity=r,
        hertz=hertz,
        hertz_g=g,
        contact_law=law,
        us0=us0,
        uv0=uv0,
        uv_ref=uv_ref,
        p0=p0,
        p_static=p_static,
        vv0=vv0,
        av0=av0,
    )


def _lead_in_cached(case, vehicle, structure, x0, us0, uv_ref, p_ref, r_lead, law):
    """The lead-in's end state, cached on the structure: the depths and placements of a defect on
    the bridge leave the profile before the start as it is, so the points of one speed and seed
    share one lead-in. The static state (``us0, uv_ref, p_ref``) follows from the vehicle, the
    start and the structure, all in the key. The key holds a sample of the profile's rows, not
    all of it (hashing a 3 s lead-in's profile took 0.25 ms a run); the entry keeps the whole
    profile and a hit is taken only when it is equal, else the profile's digest is added to the
    key."""
    sim = case.simulation
    key = (
        *_vehicle_key(case), x0.tobytes(),
        sim.time_step, sim.newmark_gamma, sim.newmark_beta,
        r_lead.shape, _sample_rows(r_lead).tobytes(),
    )  # fmt: skip

    def run() -> tuple[np.ndarray, tuple]:
        return r_lead.copy(), _run_lead_in(case, vehicle, structure, x0, us0, uv_ref, p_ref, r_lead, law)

    profile, state = cached(structure, "lead_in", key, run)
    if not np.array_equal(profile, r_lead):  # profiles that agree at the sampled rows only
        digest = hashlib.blake2b(np.ascontiguousarray(r_lead).tobytes(), digest_size=16).digest()
        profile, state = cached(structure, "lead_in", (*key, digest), run)
    return tuple(a.copy() for a in state)


LEAD_IN_KEY_ROWS = 64
"""Rows of the lead-in's profile that its cache key holds (evenly spaced); a hit is confirmed on
the whole profile, which the entry keeps."""


def _sample_rows(r: np.ndarray) -> np.ndarray:
    """About :data:`LEAD_IN_KEY_ROWS` evenly spaced rows of ``r``, the last included."""
    step = max(1, r.shape[0] // LEAD_IN_KEY_ROWS)
    return np.ascontiguousarray(r[::-step])


def _run_lead_in(case, vehicle, structure, x0, us0, uv_ref, p_ref, r_lead, law):
    """The vehicle's end state after the lead-in over ``r_lead`` (faded in) on the static rail."""
    from .leadin import FADE_FRACTION, lead_in
    from .newmark import newmark_coefficients

    sim = case.simulation
    n = r_lead.shape[0]
    nf = max(1, int(FADE_FRACTION * (n - 1)))
    w = np.ones(n)
    w[:nf] = 0.5 * (1.0 - np.cos(np.pi * np.arange(nf) / nf))
    profile = r_lead * w[:, None]
    idx, shp = structure.shape_at(x0)
    rail = np.einsum("ij,ij->i", shp, us0[idx])
    cdof = vehicle.contact_dof
    springs = cdof >= 0
    compression = np.where(springs, uv_ref[np.maximum(cdof, 0)] - rail, 0.0)
    k = vehicle.contact_stiffness.astype(float).copy()
    if law is not None and not isinstance(law, LinearContact):
        k[springs] = law.tangent(compression[springs])  # linearised at the static compression
    coef = newmark_coefficients(sim.time_step, sim.newmark_gamma, sim.newmark_beta)
    return lead_in(
        vehicle.mass, vehicle.damping, vehicle.stiffness, vehicle.gravity, cdof, k,
        vehicle.contact_damping.astype(float), p_ref, compression, rail, profile, sim.time_step, coef, uv_ref,
    )  # fmt: skip
