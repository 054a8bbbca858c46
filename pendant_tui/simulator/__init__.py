"""Protocol-faithful controller simulator (imports ``protocol`` only).

``Simulator(SimConfig(...))`` runs in the caller's event loop; ``EmbeddedSimulator`` runs it in a
thread of its own. Creating a Simulator registers every handler module (core, jobs, files, crafts, iofunc).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

__all__ = ["EmbeddedSimulator", "MotionError", "MotionStopped", "SimConfig", "Simulator", "default_state_dir"]

_EXPORTS = {
    "EmbeddedSimulator": "server",
    "SimConfig": "server",
    "Simulator": "server",
    "MotionError": "motion",
    "MotionStopped": "motion",
    "default_state_dir": "state",
}


def __getattr__(name: str):
    # Lazy: the CLI imports this package to list sub-commands; the simulator loads on first use.
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(name)
    from importlib import import_module

    return getattr(import_module(f".{module}", __name__), name)


if TYPE_CHECKING:
    from .motion import MotionError, MotionStopped
    from .server import EmbeddedSimulator, SimConfig, Simulator
    from .state import default_state_dir
