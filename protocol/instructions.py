"""Job program instructions (the instruction JSON and its listing line).

The implementation lives in :mod:`protocol.models.instructions` (it is a payload model); this module
is the short import path: ``from protocol.instructions import Instruction``.
"""

from .models.instructions import *  # noqa: F403
from .models.instructions import __all__  # noqa: F401
