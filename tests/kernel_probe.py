"""What the forked-process tests probe: the kernels a process has compiled or loaded. A test's
script (``python -c``) puts ``tests/`` on its path and imports it (:data:`IMPORT`)."""

from __future__ import annotations

import sys
from pathlib import Path

IMPORT = f"import sys\nsys.path.insert(0, {str(Path(__file__).resolve().parent)!r})\nfrom kernel_probe import loaded\n"
"""The lines that give a test's script :func:`loaded`."""


def loaded() -> dict[str, int]:
    """Every railcomfort kernel's number of compiled or loaded signatures in this process."""
    from numba.core.registry import CPUDispatcher

    return {
        f"{module.__name__}.{name}": len(kernel.overloads)
        for module in list(sys.modules.values())
        if (getattr(module, "__name__", None) or "").startswith("railcomfort")
        for name, kernel in list(vars(module).items())
        if isinstance(kernel, CPUDispatcher)
    }
