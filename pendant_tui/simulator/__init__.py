"""Protocol-faithful controller simulator (imports ``protocol`` only).

``Simulator(SimConfig(...))`` runs in the caller's event loop; ``EmbeddedSimulator`` runs it in a
thread of its own. Importing the package registers every handler module (core, jobs, files, crafts).
"""

from .motion import MotionError, MotionStopped
from .server import EmbeddedSimulator, SimConfig, Simulator
from .state import default_state_dir

# handler modules register themselves with registry.handles on import
from . import core  # noqa: E402,F401
from . import jobs  # noqa: E402,F401
from . import files  # noqa: E402,F401
from . import crafts  # noqa: E402,F401

__all__ = ["EmbeddedSimulator", "MotionError", "MotionStopped", "SimConfig", "Simulator", "default_state_dir"]
