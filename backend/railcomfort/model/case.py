"""The case schema: everything one simulation needs, in SI units.

One pydantic model family. ``Case()`` is the default preset (``paper-example``); a
partial JSON document overrides only what it names; unknown fields are an error; JSON
round trips are lossless (``Case.model_validate_json(case.model_dump_json()) == case``).

Conventions (see docs/model.md): x along the track [m] from the start of the approach
zone, z positive downward, pitch positive nose-up. Rail inputs are *per rail* (the track
beam stands for two rails, doubled internally); vehicle inputs are per car, per bogie and
per wheelset (both wheels).
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from ..errors import CaseError
from .contact import CONTACT_LAWS, ContactLaw, contact_law
from .display import section_schema_extra

G_ACC = 9.81  # gravitational acceleration [m/s²]
DEFAULT_ZONE_LENGTH = 30.0  # approach and exit zones when left empty, at least [m]

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]


class _Section(BaseModel):
    # display units, relevance and the brief travel in the JSON Schema (model/display.py)
    model_config = ConfigDict(
        extra="forbid", validate_assignment=True, allow_inf_nan=False, json_schema_extra=section_schema_extra
    )


def typical(lo: float, hi: float) -> dict[str, Any]:
    """Field keywords for a quantity's typical range [field unit]: accepted outside it, with a warning.

    The hard bounds (``gt``/``ge``/``le`` on the field) refuse nonsense at the door; the typical
    range, carried in the JSON Schema as ``x-typical``, marks values that are possible but
    unusual. :meth:`Case.warnings` reports every field outside its range.
    """
    return {"json_schema_extra": {"x-typical": [lo, hi]}}


# --------------------------------------------------------------------------- vehicle


class Contact(_Section):
    """Wheel–rail contact law (docs/model.md §3; the laws live in ``model/contact.py``)."""

    model: Literal[tuple(CONTACT_LAWS)] = Field(  # type: ignore[valid-type]
        "linear",
        description="Contact law: "
        + "; ".join(f"'{name}' {law.description}" for name, law in CONTACT_LAWS.items())
        + "; no tension in any.",
    )
    stiffness: Positive = Field(
        2.3e9,
        le=1e12,
        **typical(1e8, 1e10),
        description="Linear contact stiffness per wheelset (both wheels) [N/m]; ignored by the Hertz law.",
    )
    wheel_radius: Positive = Field(
        0.43, le=2.0, description="Wheel rolling radius, used by the Hertz law [m]."
    )

    def law(self) -> ContactLaw:
        """The contact law with these parameters."""
        return contact_law(self.model, **self.model_dump(exclude={"model"}))


class Vehicle(_Section):
    """The vehicle: a railway car (default), a sprung mass or a set of moving forces."""

    type: Literal["car", "sprung_mass", "moving_force"] = Field(
        "car",
        description="Vehicle model: 'car' (10 DOF + one per passenger group), 'sprung_mass', 'moving_force'.",
    )
    car_body_mass: Positive = Field(
        32_000.0, le=2e5, **typical(5e3, 8e4), description="Car body mass, passengers excluded [kg]."
    )
    car_body_pitch_inertia: Positive = Field(
        1.594e6, le=1e8, **typical(1e5, 1e7), description="Car body pitch moment of inertia [kg·m²]."
    )
    bogie_mass: Positive = Field(
        3_040.0, le=5e4, **typical(500.0, 1e4), description="Mass of one bogie frame [kg]."
    )
    bogie_pitch_inertia: Positive = Field(
        3_930.0, le=1e5, **typical(300.0, 1e4), description="Pitch moment of inertia of one bogie [kg·m²]."
    )
    wheelset_mass: Positive = Field(
        1_000.0,
        le=2e4,
        **typical(300.0, 3e3),
        description="Mass of one wheelset (both wheels and axle) [kg].",
    )
    primary_stiffness: Positive = Field(
        1.18e6, le=1e9, **typical(1e5, 1e7), description="Primary suspension stiffness per wheelset [N/m]."
    )
    primary_damping: NonNegative = Field(
        3.92e4, le=1e7, **typical(0.0, 2e5), description="Primary suspension damping per wheelset [N·s/m]."
    )
    secondary_stiffness: Positive = Field(
        5.3e5, le=1e9, **typical(1e5, 5e6), description="Secondary suspension stiffness per bogie [N/m]."
    )
    secondary_damping: NonNegative = Field(
        9.02e4, le=1e7, **typical(0.0, 3e5), description="Secondary suspension damping per bogie [N·s/m]."
    )
    bogie_spacing: Positive = Field(
        17.5, le=50.0, **typical(5.0, 25.0), description="Distance between the bogie centres, 2·lc [m]."
    )
    wheelbase: Positive = Field(
        2.5,
        le=10.0,
        **typical(1.5, 4.0),
        description="Distance between the two wheelsets of a bogie, 2·lt [m].",
    )
    car_length: Positive = Field(
        20.0, le=60.0, **typical(8.0, 30.0), description="Car body length over the ends [m]."
    )
    cars: int = Field(1, ge=1, le=16, description="Number of identical cars in the train [-].")
    car_spacing: Positive = Field(
        20.0,
        le=100.0,
        description="Distance between the centres of consecutive cars [m] (used when cars > 1).",
    )
    contact: Contact = Field(default_factory=Contact, description="Wheel–rail contact law.")
    mass: Positive = Field(5_750.0, le=1e6, description="Sprung mass (type 'sprung_mass') [kg].")
    stiffness: Positive = Field(
        1.595e6, le=1e10, description="Spring under the sprung mass, which is its contact [N/m]."
    )
    damping: NonNegative = Field(0.0, le=1e8, description="Dashpot under the sprung mass [N·s/m].")
    force: float = Field(
        1.0e5,
        ge=-1e7,
        le=1e7,
        allow_inf_nan=False,
        description="Each moving force (type 'moving_force'), positive downward [N].",
    )
    axle_offsets: list[Annotated[float, Field(ge=0, le=1_000.0, allow_inf_nan=False)]] = Field(
        default_factory=lambda: [0.0],
        min_length=1,
        max_length=64,
        description="Distance of each moving force behind the first one [m]; starts with 0.",
    )

    @field_validator("axle_offsets")
    @classmethod
    def _offsets_sorted(cls, v: list[float]) -> list[float]:
        if v[0] != 0.0:
            raise ValueError(f"must start with 0 (the first force is the reference), got {v[0]}")
        if any(b < a for a, b in zip(v, v[1:])):
            raise ValueError(f"must be non-decreasing distances behind the first force [m], got {v}")
        return v

    @model_validator(mode="after")
    def _geometry(self) -> Vehicle:
        if self.type == "car":
            if self.wheelbase >= self.bogie_spacing:
                raise ValueError(
                    f"vehicle.wheelbase must be < vehicle.bogie_spacing ({self.bogie_spacing} m), got {self.wheelbase}"
                )
            span = self.bogie_spacing + self.wheelbase
            if span > self.car_length + 1e-9:
                raise ValueError(
                    f"vehicle.car_length must be >= bogie_spacing + wheelbase ({span} m) so the wheels lie under "
                    f"the body, got {self.car_length}"
                )
            if self.cars > 1 and self.car_spacing < self.car_length:
                raise ValueError(
                    f"vehicle.car_spacing must be >= vehicle.car_length ({self.car_length} m), got {self.car_spacing}"
                )
        return self

    # Geometry helpers (derived, never stored).
    def contact_offsets(self) -> list[float]:
        """Offsets of every contact point from the reference point, + ahead [m], front first."""
        if self.type == "moving_force":
            return [-o for o in self.axle_offsets]
        if self.type == "sprung_mass":
            return [0.0]
        lc, lt = self.bogie_spacing / 2, self.wheelbase / 2
        one = [lc + lt, lc - lt, -lc + lt, -lc - lt]
        return [o - k * self.car_spacing for k in range(self.cars) for o in one]

    def wheel_spread(self) -> float:
        """Distance from the first to the last contact point [m]."""
        offs = self.contact_offsets()
        return max(offs) - min(offs)


# --------------------------------------------------------------------------- passengers


class PassengerGroup(_Section):
    """One lumped passenger group on a spring–damper attached to the car body."""

    name: str = Field(..., pattern=r"^[a-z][a-z0-9_]{0,31}$", description="Group name, used in result names.")
    position: float = Field(
        ..., ge=-50.0, le=50.0, description="Offset from the car centre along the body, + ahead [m]."
    )
    mass: Positive = Field(
        2_475.0, le=2e4, **typical(0.0, 1e4), description="Group mass (33 occupants × 75 kg by default) [kg]."
    )
    stiffness: Positive = Field(
        6.6e5, le=1e9, **typical(1e4, 5e6), description="Passenger–body stiffness of the group [N/m]."
    )
    damping: NonNegative = Field(1.98e4, le=1e7, description="Passenger–body damping of the group [N·s/m].")


def _default_groups() -> list[PassengerGroup]:
    return [
        PassengerGroup(name="front", position=8.75),
        PassengerGroup(name="middle", position=0.0),
        PassengerGroup(name="rear", position=-8.75),
    ]


class Passengers(_Section):
    """Passengers lumped into groups (the seed: 99 × 75 kg in three groups)."""

    groups: list[PassengerGroup] = Field(
        default_factory=_default_groups,
        max_length=32,
        description="Passenger groups; default front/middle/rear above the bogies and at the centre.",
    )

    @field_validator("groups")
    @classmethod
    def _unique(cls, v: list[PassengerGroup]) -> list[PassengerGroup]:
        names = [g.name for g in v]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"group names must be unique, got duplicates {dup}")
        return v


# --------------------------------------------------------------------------- track


class Rail(_Section):
    """One rail (the model doubles it for the two rails of the track)."""

    youngs_modulus: Positive = Field(
        2.1e11, le=1e12, **typical(1.5e11, 2.5e11), description="Rail Young's modulus [Pa]."
    )
    second_moment: Positive = Field(
        3.203e-5, le=1e-2, **typical(5e-6, 1e-4), description="Rail second moment of area, one rail [m⁴]."
    )
    area: Positive = Field(7.708e-3, le=0.1, description="Rail cross-section area, one rail [m²].")
    mass_per_length: Positive = Field(
        60.0, le=500.0, **typical(30.0, 80.0), description="Rail mass per metre, one rail [kg/m]."
    )


class Fastener(_Section):
    """Discrete rail fasteners (rail pads), one per rail at each support."""

    stiffness: Positive = Field(
        4.5e7, le=1e10, **typical(5e6, 5e8), description="Fastener stiffness, one rail [N/m]."
    )
    damping: NonNegative = Field(
        8.4333e5, le=1e8, description="Fastener damping, one rail [N·s/m] (seed value as printed)."
    )
    spacing: Positive = Field(0.6, ge=0.2, le=2.0, description="Fastener spacing along the track [m].")


class Slab(_Section):
    """Floating slab: rigid units on bearings over the bridge."""

    mass_per_length: Positive = Field(1_500.0, le=1e5, description="Slab mass per metre of track [kg/m].")
    unit_length: Positive = Field(
        0.6,
        ge=0.2,
        le=30.0,
        description="Nominal slab unit length [m]; units of >= 2 fastener bays also pitch.",
    )
    bearing_stiffness: Positive = Field(
        4.5e11, le=1e13, description="Bearing stiffness under one slab unit [N/m]."
    )
    bearing_damping: NonNegative = Field(
        0.0, le=1e9, description="Bearing damping under one slab unit [N·s/m]."
    )


class Track(_Section):
    """The track over the bridge and its approach and exit zones."""

    type: Literal["double_layer", "rail_on_fasteners", "none"] = Field(
        "double_layer",
        description="'double_layer': rail–fasteners–slab–bearings–bridge; 'rail_on_fasteners': rail fastened "
        "to the bridge; 'none': wheels run on the bridge beam (rigid ground off the bridge).",
    )
    rail: Rail = Field(default_factory=Rail)
    fastener: Fastener = Field(default_factory=Fastener)
    slab: Slab = Field(default_factory=Slab)
    elements_per_bay: int = Field(2, ge=1, le=8, description="Rail beam elements per fastener bay [-].")
    approach_length: Positive | None = Field(
        None,
        le=2_000.0,
        description="Rigid-ground zone before the bridge [m]; empty: 30 m, or more when the train and the "
        "evaluation window need it (the train's wheel spread + 3 m + the window's margin).",
    )
    exit_length: Positive | None = Field(
        None,
        le=2_000.0,
        description="Rigid-ground zone after the bridge [m]; empty: as for approach_length.",
    )


# --------------------------------------------------------------------------- bridge


class Bridge(_Section):
    """A row of simply supported spans."""

    spans: int = Field(1, ge=1, le=20, description="Number of simply supported spans in a row [-].")
    span_length: Positive = Field(
        30.0, ge=2.0, le=200.0, description="Length of each span, support to support [m]."
    )
    bending_stiffness: Positive = Field(
        1.1e11, le=1e14, **typical(1e9, 1e13), description="Girder bending stiffness E·I [N·m²]."
    )
    mass_per_length: Positive = Field(
        1.6e4,
        le=1e6,
        **typical(1e3, 1e5),
        description="Girder mass per metre, track dead load included [kg/m].",
    )
    damping_ratio: float = Field(
        0.02,
        ge=0.0,
        lt=1.0,
        description="Rayleigh damping ratio of the first two modes of a span [-]; with damping "
        "'en1991_table_6_6' it is set from EN 1991-2 Table 6.6 (+ Δζ) and any given value is replaced.",
    )
    elements_per_span: int = Field(
        20,
        ge=2,
        le=400,
        description="Minimum beam elements per span [-]; the mesh also has a node at every support.",
    )
    damping: Literal["ratio", "en1991_table_6_6"] = Field(
        "ratio",
        description="'ratio': damping_ratio as given; 'en1991_table_6_6': damping_ratio from EN 1991-2 "
        "Table 6.6 for bridge_type and span_length (the code's lower limit), plus the additional damping "
        "of eq. 6.13 / Fig. 6.15 when additional_damping is on.",
    )
    bridge_type: Literal["steel_composite", "prestressed_concrete", "reinforced_concrete"] = Field(
        "prestressed_concrete",
        description="Deck type for EN 1991-2 Table 6.6: steel and composite, prestressed concrete, or "
        "filler beam and reinforced concrete.",
    )
    additional_damping: bool = Field(
        False,
        description="Add Δζ of EN 1991-2 eq. 6.13 (Fig. 6.15; spans < 30 m), which stands for vehicle–bridge "
        "interaction: for moving-force analyses only (6.4.6.3.1(3)); damping 'en1991_table_6_6' only.",
    )
    track_form: Literal["ballasted", "direct_fastened"] = Field(
        "ballasted",
        description="Track on the deck, for the EN 1990 A2.4.4.2.1 deck acceleration limit: 'ballasted' "
        "(3.5 m/s²) or 'direct_fastened' (5 m/s²).",
    )

    @model_validator(mode="before")
    @classmethod
    def _code_damping(cls, data: Any) -> Any:
        # Table 6.6 sets the ratio the solver uses, so a stored case replays with the same damping.
        if isinstance(data, dict) and data.get("damping") == "en1991_table_6_6":
            from ..codes.damping import damping_ratio

            length = data.get("span_length", cls.model_fields["span_length"].default)
            kind = data.get("bridge_type", cls.model_fields["bridge_type"].default)
            extra = data.get("additional_damping", False)
            try:
                data = {**data, "damping_ratio": damping_ratio(kind, float(length), bool(extra))}
            except (TypeError, ValueError):
                pass  # the field validators report the bad span or type
        return data

    def code_damping_percent(self) -> dict[str, float]:
        """EN 1991-2 Table 6.6 ζ and eq. 6.13 Δζ for this span and type [%] (shown with the checks)."""
        from ..codes.damping import additional_damping, table_6_6

        return {
            "table_6_6": table_6_6(self.bridge_type, self.span_length),
            "additional": additional_damping(self.span_length),
        }


# --------------------------------------------------------------------------- irregularity


class MeasuredProfile(_Section):
    """A measured vertical profile: r at positions x (positive r = rail surface lower)."""

    x: list[float] = Field(
        ..., min_length=2, max_length=2_000_000, description="Positions along the track [m]."
    )
    r: list[float] = Field(
        ..., min_length=2, max_length=2_000_000, description="Irregularity, + downward [m]."
    )

    @model_validator(mode="after")
    def _check(self) -> MeasuredProfile:
        if len(self.x) != len(self.r):
            raise ValueError(f"x and r must have the same length, got {len(self.x)} and {len(self.r)}")
        for i, (a, b) in enumerate(zip(self.x, self.x[1:])):
            if not b > a:
                raise ValueError(f"x must be strictly increasing, but x[{i + 1}] = {b} <= x[{i}] = {a}")
        bad = next((i for i, v in enumerate(self.r) if abs(v) > 0.05), None)
        if bad is not None:
            raise ValueError(f"r must lie within ±0.05 m, got r[{bad}] = {self.r[bad]}")
        return self


Placement = Literal["peak", "valley", "middle", "position"]
PLACEMENTS: tuple[str, ...] = ("peak", "valley", "middle")
"""The placements found on the random profile (a study's defect placements); 'position' is given."""

SEED_MAX = 2**63 - 1
"""Largest random seed [-]."""


class Abruptness(_Section):
    """The seed's local defect: a smooth dip (depth > 0) or bump (depth < 0)."""

    depth: float = Field(
        0.0, ge=-0.01, le=0.01, description="Defect depth, + dip (rail lower) [m]; the seed uses 0–3 mm."
    )
    length: Positive = Field(1.0, le=20.0, description="Defect length (full width of the cosine dip) [m].")
    placement: Placement = Field(
        "peak",
        description="Where on the bridge: at the profile's peak, valley, a mean-level crossing, or at 'position'.",
    )
    position: float | None = Field(None, description="Centre of the defect for placement 'position' [m].")

    @model_validator(mode="after")
    def _position(self) -> Abruptness:
        if self.placement == "position" and self.position is None:
            raise ValueError("irregularity.abruptness.position is required when placement is 'position'")
        return self


Spectrum = Literal["fra", "none", "measured", "german_high", "german_low", "chinese_ballastless"]


class Irregularity(_Section):
    """Vertical track irregularity: a random profile plus an optional local defect."""

    spectrum: Spectrum = Field(
        "fra",
        description="'fra' (US FRA classes), 'none', 'measured', 'german_high', 'german_low', "
        "'chinese_ballastless'.",
    )
    fra_class: int = Field(4, ge=1, le=6, description="FRA track class, 1 (worst) to 6 (best) [-].")
    wavelength_min: Positive = Field(1.0, ge=0.05, description="Shortest wavelength sampled [m].")
    wavelength_max: Positive = Field(50.0, le=1_000.0, description="Longest wavelength sampled [m].")
    harmonics: int = Field(
        2000, ge=1, le=100_000, description="Number of cosines in the trigonometric series [-]."
    )
    seed: int = Field(1, ge=0, le=SEED_MAX, description="Random seed of the phases [-].")
    extent: Literal["bridge", "everywhere"] = Field(
        "everywhere",
        description="'everywhere': the profile covers the whole line, before, on and after the bridge; "
        "'bridge': the bridge only, faded out beyond each bridge end.",
    )
    taper_length: NonNegative = Field(
        10.0,
        le=500.0,
        description="Extent 'bridge': length of the fade outside each bridge end [m]; lengthened where needed "
        "so the fade is never steeper than the profile's own r.m.s. slope.",
    )
    profile: MeasuredProfile | None = Field(None, description="Measured profile for spectrum 'measured'.")
    abruptness: Abruptness = Field(default_factory=Abruptness)

    @model_validator(mode="after")
    def _band(self) -> Irregularity:
        if self.wavelength_min >= self.wavelength_max:
            raise ValueError(
                f"irregularity.wavelength_min must be < wavelength_max ({self.wavelength_max} m), "
                f"got {self.wavelength_min}"
            )
        if self.spectrum == "measured" and self.profile is None:
            raise ValueError("irregularity.profile is required when spectrum is 'measured'")
        return self


# --------------------------------------------------------------------------- simulation


class Simulation(_Section):
    """Time integration (Newmark-β) and run length."""

    speed: Positive = Field(20.0, le=150.0, description="Train speed, constant [m/s].")
    time_step: Positive = Field(
        5e-4, ge=1e-6, le=0.05, **typical(1e-5, 2e-3), description="Time step Δt [s]."
    )
    newmark_gamma: float = Field(0.505, ge=0.5, le=1.0, description="Newmark γ [-] (seed 0.505).")
    newmark_beta: float = Field(0.25250625, gt=0.0, le=0.5, description="Newmark β [-] (seed 0.25·(γ+0.5)²).")
    tail_time: NonNegative = Field(0.0, le=60.0, description="Free-vibration time after the run [s].")
    lead_in_time: NonNegative = Field(
        3.0,
        le=60.0,
        description="Time the vehicle runs over the profile before the run starts [s], on the track held at "
        "its static shape (vehicle-only model), so that its state on reaching the bridge does not depend "
        "on where the run starts; 0 starts from rest.",
    )
    max_contact_iterations: int = Field(
        25, ge=1, le=1000, description="Cap on contact-state iterations within one step [-]."
    )


Window = Literal["bridge", "bridge_margin", "custom", "all"]
WINDOWS: tuple[str, ...] = ("bridge", "bridge_margin", "custom", "all")
"""The evaluation windows (:class:`Evaluation`)."""


class Evaluation(_Section):
    """How comfort is evaluated."""

    window: Window = Field(
        "bridge",
        description="'bridge': while the car is on the bridge; 'bridge_margin': from `margin` before the car "
        "reaches the bridge to `margin` after it leaves; 'custom': while the first car's centre is between "
        "`window_start` and `window_end`; 'all': the whole run.",
    )
    margin: NonNegative = Field(
        30.0, le=1_000.0, description="Window 'bridge_margin': distance before and after the bridge [m]."
    )
    window_start: float | None = Field(
        None, description="Window 'custom': position of the first car's centre where it starts [m]."
    )
    window_end: float | None = Field(
        None, description="Window 'custom': position of the first car's centre where it ends [m]."
    )
    sperling_method: Literal["filter", "peak"] = Field(
        "filter", description="Sperling Wz form reported as 'sperling': 'filter' or 'peak'."
    )
    carriage_points: int = Field(
        21, ge=2, le=501, description="Number of interpolated seat positions along the car body [-]."
    )

    @model_validator(mode="after")
    def _custom(self) -> Evaluation:
        if self.window == "custom":
            if self.window_start is None or self.window_end is None:
                raise ValueError(
                    "evaluation.window_start and window_end are required when window is 'custom'"
                )
            if not self.window_end > self.window_start:
                raise ValueError(
                    f"evaluation.window_end must be > window_start ({self.window_start:g} m), got {self.window_end:g}"
                )
        return self


# --------------------------------------------------------------------------- the case


class Case(_Section):
    """One simulation case. ``Case()`` is the default preset ``paper-example``."""

    vehicle: Vehicle = Field(default_factory=Vehicle)
    passengers: Passengers = Field(default_factory=Passengers)
    track: Track = Field(default_factory=Track)
    bridge: Bridge = Field(default_factory=Bridge)
    irregularity: Irregularity = Field(default_factory=Irregularity)
    simulation: Simulation = Field(default_factory=Simulation)
    evaluation: Evaluation = Field(default_factory=Evaluation)

    @model_validator(mode="after")
    def _consistent(self) -> Case:
        v = self.vehicle
        if v.type == "car":
            half = v.car_length / 2
            for i, g in enumerate(self.passengers.groups):
                if abs(g.position) > half + 1e-9:
                    raise ValueError(
                        f"passengers.groups[{i}].position must lie on the body, within ±{half} m, got {g.position}"
                    )
        need = self.needed_zone_length
        for name in ("approach_length", "exit_length"):
            got = getattr(self.track, name)
            if got is not None and got < need:
                margin = self.evaluation.margin if self.evaluation.window == "bridge_margin" else 0.0
                why = f" plus the window margin {margin:g} m" if margin else ""
                raise ValueError(
                    f"track.{name} must be >= {need:g} m (the train's wheel spread {v.wheel_spread():g} m plus "
                    f"3 m{why}, so the whole train starts and ends on rigid ground; leave it empty to have it "
                    f"follow the train), got {got:g}"
                )
        ev = self.evaluation
        if ev.window == "custom" and ev.window_start is not None:
            lo = max(v.contact_offsets()) - min(v.contact_offsets()) + 1.0 - max(v.contact_offsets())
            if ev.window_start < lo:
                raise ValueError(
                    f"evaluation.window_start must be >= {lo:g} m (the whole train must stand on the line, "
                    f"x >= 0, when the window starts), got {ev.window_start:g}"
                )
        ab = self.irregularity.abruptness
        if ab.placement == "position" and ab.position is not None:
            lo, hi = self.bridge_start, self.bridge_end
            if not lo <= ab.position <= hi:
                raise ValueError(
                    f"irregularity.abruptness.position must lie on the bridge, {lo:g}–{hi:g} m, got {ab.position:g}"
                )
        return self

    # ---- derived geometry [m]
    @property
    def needed_zone_length(self) -> float:
        """Shortest approach (and exit) zone for this train and evaluation window [m]."""
        margin = self.evaluation.margin if self.evaluation.window == "bridge_margin" else 0.0
        return self.vehicle.wheel_spread() + 3.0 + margin

    @property
    def approach_length(self) -> float:
        """``track.approach_length``, or when empty the larger of 30 m and :attr:`needed_zone_length` [m]."""
        given = self.track.approach_length
        return given if given is not None else max(DEFAULT_ZONE_LENGTH, self.needed_zone_length)

    @property
    def exit_length(self) -> float:
        """``track.exit_length``, or when empty as for :attr:`approach_length` [m]."""
        given = self.track.exit_length
        return given if given is not None else max(DEFAULT_ZONE_LENGTH, self.needed_zone_length)

    @property
    def bridge_length(self) -> float:
        return self.bridge.spans * self.bridge.span_length

    @property
    def bridge_start(self) -> float:
        return self.approach_length

    @property
    def bridge_end(self) -> float:
        return self.approach_length + self.bridge_length

    @property
    def line_length(self) -> float:
        return self.bridge_end + self.exit_length

    def solve_key(self) -> str:
        """JSON of the case with the fields that cannot change its result made equal.

        Two cases with the same key give the same run: with a zero abruptness depth the
        defect's placement, position and length do not matter. A study solves such points once.
        """
        case = self
        if self.irregularity.abruptness.depth == 0.0:  # the default defect, whose depth is 0 too
            irregularity = self.irregularity.model_copy(update={"abruptness": Abruptness()})
            case = self.model_copy(update={"irregularity": irregularity})
        # the schema's serialiser (fields in the model's order): 25 µs a key, against 60 µs for a
        # dict dump sorted by json (a 6 480-run study takes one key per run before its workers start)
        return case.model_dump_json()

    def updated(self, updates: dict[str, Any]) -> Case:
        """A validated copy with fields set: ``case.updated({"simulation.speed": 30})``.

        Keys are dotted paths (or sections with nested values, see :func:`merge_overrides`);
        every path must name an existing field. All updates are applied before validation, so
        fields that must change together can.
        """
        return Case.model_validate(merge_overrides(self.model_dump(), updates, strict=True))

    def warnings(self) -> list[str]:
        """Questionable but accepted choices, carried into the result."""
        out: list[str] = list(_outside_typical(self, ""))
        sim, v = self.simulation, self.vehicle
        b = self.bridge
        if b.damping == "en1991_table_6_6" and b.additional_damping and v.type != "moving_force":
            out.append(
                "bridge.additional_damping adds EN 1991-2 eq. 6.13's Δζ, which stands for vehicle–bridge "
                f"interaction in moving-force analyses (6.4.6.3.1(3)); with a '{v.type}' vehicle the "
                "interaction is modelled, so it is counted twice"
            )
        if v.type == "car":
            k = _contact_tangent_stiffness(self)
            f_contact = math.sqrt(k / v.wheelset_mass) / (2 * math.pi)
            steps = 1.0 / (f_contact * sim.time_step)
            if steps < 6.0:
                out.append(
                    f"simulation.time_step {sim.time_step:g} s resolves the wheel–rail contact frequency "
                    f"({f_contact:.0f} Hz) with only {steps:.1f} steps per period; 6 or more are needed for a "
                    f"trustworthy contact force (time_step <= {1 / (6 * f_contact):.2g} s)"
                )
        g = sim.newmark_gamma
        if sim.newmark_beta < 0.25 * (g + 0.5) ** 2 - 1e-12:
            out.append(
                f"simulation.newmark_beta {sim.newmark_beta:g} < 0.25·(γ+0.5)² = {0.25 * (g + 0.5) ** 2:g}: "
                "the scheme is only conditionally stable"
            )
        bay = self.track.fastener.spacing / self.track.elements_per_bay
        if self.track.type != "none" and sim.speed * sim.time_step > bay:
            out.append(
                f"a wheel crosses more than one rail element per step ({sim.speed * sim.time_step:.3g} m > {bay:.3g} m)"
            )
        return out


MAX_PATH_PARTS = 32
"""Most parts a dotted override key may have (case fields are at most 4 deep)."""


def merge_overrides(
    data: dict[str, Any], overrides: dict[str, Any], *, strict: bool = False
) -> dict[str, Any]:
    """The one override merger: ``data`` (a case as plain JSON) with ``overrides`` applied, in place.

    Keys are dotted paths (``"simulation.speed"``) or section names with nested values
    (``{"simulation": {"speed": 30}}``), freely mixed; a nested section merges into the one
    there, a value replaces. ``strict``: every path must name a field ``data`` already has
    (a typo is an error here rather than later); otherwise new keys are added and the schema
    judges them. Errors are :class:`~railcomfort.errors.CaseError` naming the path.
    """
    for key, value in overrides.items():
        parts = str(key).split(".")
        if len(parts) > MAX_PATH_PARTS:
            shown = str(key)[:60] + ("…" if len(str(key)) > 60 else "")
            raise CaseError(
                "overrides",
                f"the key {shown!r} has {len(parts)} dotted parts; at most {MAX_PATH_PARTS} are allowed",
            )
        node = data
        for i, k in enumerate(parts[:-1]):
            nxt = node.get(k) if isinstance(node, dict) else None
            if not isinstance(nxt, dict):
                if strict or (nxt is not None):
                    raise CaseError(".".join(parts[: i + 1]), "no such case section", value)
                nxt = node[k] = {}
            node = nxt
        last = parts[-1]
        here = node.get(last)
        if strict and last not in node:
            raise CaseError(str(key), "no such case field", value)
        if isinstance(value, dict) and isinstance(here, dict):
            merge_overrides(here, value, strict=strict)
        elif isinstance(value, dict) and value and here is not None and not isinstance(here, dict):
            raise CaseError(str(key), "is a value, not a section", value)
        else:
            node[last] = value
    return data


def _outside_typical(section: BaseModel, prefix: str):
    """'field value is outside the typical range' for every field with an ``x-typical`` range."""
    for name, info in type(section).model_fields.items():
        value = getattr(section, name)
        path = f"{prefix}{name}"
        if isinstance(value, BaseModel):
            yield from _outside_typical(value, path + ".")
        elif isinstance(value, list):
            for i, item in enumerate(value):
                if isinstance(item, BaseModel):
                    yield from _outside_typical(item, f"{path}[{i}].")
        extra = info.json_schema_extra
        if isinstance(extra, dict) and "x-typical" in extra and isinstance(value, (int, float)):
            lo, hi = extra["x-typical"]
            if not lo <= value <= hi:
                unit = (
                    (info.description or "").rsplit("[", 1)[-1].split("]")[0]
                    if "[" in (info.description or "")
                    else ""
                )
                yield f"{path} {value:g} {unit} is outside the typical range {lo:g}–{hi:g} {unit}; check the value".replace(
                    "  ", " "
                )


def _contact_tangent_stiffness(case: Case) -> float:
    """Tangent stiffness of the contact law per wheelset at the static wheelset load [N/m]."""
    v = case.vehicle
    total = (
        v.car_body_mass + 2 * v.bogie_mass + 4 * v.wheelset_mass + sum(g.mass for g in case.passengers.groups)
    )
    law = v.contact.law()
    return float(law.tangent(law.compression(total * G_ACC / 4)))


_LEADING_PATH = re.compile(r"^([a-z_]+(?:\.[a-z_]+|\[\d+\])+) ")


def validation_errors(exc: Exception) -> list[dict]:
    """Turn a pydantic ValidationError (or CaseError) into [{field, message, value}] items."""
    from pydantic import ValidationError

    if isinstance(exc, CaseError):
        return [{"field": exc.field, "message": exc.message, "value": exc.value}]
    if not isinstance(exc, ValidationError):
        return [{"field": "", "message": str(exc), "value": None}]
    items = []
    for err in exc.errors(include_url=False):
        loc = ".".join(str(p) for p in err.get("loc", ()))
        msg = err.get("msg", "invalid")
        msg = msg.removeprefix("Value error, ")
        # Cross-field checks name their field first ("track.approach_length must be ..."): use it as the path.
        m = _LEADING_PATH.match(msg)
        if m and m.group(1).split(".")[0] in Case.model_fields:
            loc, msg = m.group(1), msg[len(m.group(1)) + 1 :]
            value = None  # the message already says what was given
        else:
            value = err.get("input")
        if err.get("type") == "extra_forbidden":
            msg = "unknown field (check the spelling; `railcomfort schema` lists the fields)"
        if isinstance(value, (dict, list)) and err.get("type") not in ("extra_forbidden",):
            value = None if len(repr(value)) > 200 else value
        items.append({"field": loc, "message": msg, "value": value})
    return items


def format_errors(exc: Exception) -> str:
    """One line per problem: ``field: message (got value)``."""
    lines = []
    for e in validation_errors(exc):
        got = "" if e["value"] is None else f" (got {e['value']!r})"
        lines.append(f"{e['field'] or 'case'}: {e['message']}{got}")
    return "\n".join(lines)
