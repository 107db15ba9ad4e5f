"""Service settings: one object, read from ``RAILCOMFORT_*`` environment variables.

Every setting is listed with its default in docs/service.md.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

from pydantic import Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

import railcomfort


def default_workers() -> int:
    """The CPUs this process may use (affinity-aware), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def default_frontend_dir() -> Path:
    """``frontend/`` at the repository root (next to ``backend/``)."""
    return Path(railcomfort.__file__).resolve().parents[2] / "frontend"


class Settings(BaseSettings):
    """The service configuration (``RAILCOMFORT_<NAME>`` for each field)."""

    model_config = SettingsConfigDict(env_prefix="RAILCOMFORT_", extra="ignore")

    data_dir: Path = Field(
        Path("railcomfort-data"), description="Folder for the SQLite database and the result files (Parquet)."
    )
    database_url: str | None = Field(
        None,
        description="SQLAlchemy URL of the system of record; default sqlite in the data dir. "
        "PostgreSQL: postgresql+psycopg://user:password@host/db.",
    )
    workers: int = Field(default_factory=default_workers, ge=1, le=512, description="Local worker processes.")
    dask_scheduler: str | None = Field(
        None, description="Address of a Dask scheduler (tcp://host:8786); set: jobs run on that cluster."
    )
    api_token: SecretStr | None = Field(
        None, description="Set: every write request needs 'Authorization: Bearer <token>'."
    )
    cors_origins: Annotated[list[str], NoDecode] = Field(
        default_factory=list, description="Comma-separated origins allowed by CORS; empty = CORS closed."
    )
    max_problem_size: float = Field(
        2e9, gt=0, description="Cap on time steps × structural DOFs of one run; above it: 413."
    )
    max_steps: float = Field(
        5e6,
        gt=0,
        description="Cap on the time steps of one run (each is a row of its histories); above it: 413.",
    )
    max_run_memory: float = Field(
        2 * 2**30,
        gt=0,
        description="Cap on a run's estimated worker memory for its histories [bytes]; above it: 413.",
    )
    max_sweep_work: float = Field(
        2e11,
        gt=0,
        description="Cap on a sweep's total work, the sum over its runs of steps × DOFs (2e11 ≈ 80 min of "
        "one worker); above it: 413.",
    )
    max_samples: int = Field(100, ge=1, description="Cap on the realisations per sweep point; above it: 422.")
    trusted_hosts: Annotated[list[str], NoDecode] = Field(
        default_factory=list,
        description="Comma-separated Host names accepted (DNS-rebinding guard); empty: localhost and loopback "
        "addresses only, plus the address served on. '*' accepts any.",
    )
    max_body_bytes: int = Field(10 * 1024 * 1024, ge=1024, description="Cap on a request body [bytes]; 413.")
    max_sweep_points: int = Field(
        1000, ge=1, description="Cap on the runs of one sweep (grid points × samples); above it: 413."
    )
    frontend_dir: Path | None = Field(
        None, description="Folder served at '/'; default frontend/ of the repo."
    )
    heartbeat_timeout: float = Field(
        30.0, gt=0, description="A running job whose worker has not reported for this long [s] is re-queued."
    )
    max_attempts: int = Field(
        3, ge=1, description="A run whose worker died this many times is marked failed."
    )
    sweep_batch: int = Field(
        16,
        ge=1,
        le=64,
        description="Runs of one sweep a worker takes at once, on their first attempt, and solves in "
        "lockstep (railcomfort.solver.simulate_many); 1 solves every run alone.",
    )
    log_level: str = Field("info", description="Log level of the service and its workers.")
    interactive_workers: int = Field(
        1,
        ge=0,
        le=64,
        description="Local worker processes reserved for interactive runs (what-if re-runs and short "
        "standalone runs), besides 'workers': a short run never waits behind a sweep.",
    )
    worker_nice: int = Field(
        10,
        ge=0,
        le=19,
        description="CPU priority decrease (nice) of the normal local worker processes (the interactive "
        "ones keep the service's priority). Keeps the web process and short runs responsive while every "
        "core solves a sweep.",
    )
    instant_max_work: float = Field(
        4e7,
        gt=0,
        description="Largest work (time steps × structural DOFs) of an interactive run (4e7 ≈ 1 s of one "
        "worker): smaller standalone runs take the priority lane; a larger what-if re-run is refused (413).",
    )

    @field_validator("cors_origins", "trusted_hosts", mode="before")
    @classmethod
    def _split_origins(cls, v: object) -> object:
        if isinstance(v, str):
            return [o.strip() for o in v.split(",") if o.strip()]
        return v

    @field_validator("database_url", "dask_scheduler", "api_token", "frontend_dir", mode="before")
    @classmethod
    def _empty_is_unset(cls, v: object) -> object:
        # compose files often pass VAR= for "unset"
        return None if isinstance(v, str) and not v.strip() else v

    @property
    def data_path(self) -> Path:
        """The data directory as an absolute path (workers in other processes need it)."""
        return self.data_dir.expanduser().resolve()

    @property
    def db_url(self) -> str:
        """The database URL in force."""
        return self.database_url or f"sqlite:///{self.data_path / 'railcomfort.db'}"

    @property
    def frontend_path(self) -> Path:
        return (self.frontend_dir or default_frontend_dir()).expanduser().resolve()

    @property
    def executor_kind(self) -> str:
        return "dask" if self.dask_scheduler else "local"
