"""Digital and analog IO (0x3601..0x360B) and IO names (0x2F47..0x2F52)."""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import Field

from .base import Check, Float, Int, IoLevel, OneOf, Payload, Range, Str

#: The controller's IO name tables hold 32 entries.
IO_NAME_SLOTS = 32


class DoutSet(Payload):
    """0x3601: set digital output ``port`` (from 1) to ``status`` 0 low / 1 high."""

    port: Annotated[Int, Range(1, 4096)]
    status: Annotated[IoLevel, OneOf(0, 1)]


class IoStatus(Payload):
    """0x3603 DOUT / 0x3606 DIN: one level per port: 0 low, 1 high, -1 no such port.

    Controllers send doubles (``1.0``, ``-1.0``) and sometimes strings; inbound values are
    normalised to -1/0/1.
    """

    status: list[Annotated[IoLevel, OneOf(-1, 0, 1)]] = Field(default_factory=list)

    def level(self, port: int) -> int | None:
        """Level of ``port`` (1-based): 0/1, or None when the port does not exist."""
        if 1 <= port <= len(self.status):
            v = self.status[port - 1]
            return None if v < 0 else v
        return None

    @property
    def port_count(self) -> int:
        return sum(1 for v in self.status if v >= 0)


class AoutSet(Payload):
    """0x3607: set analog output ``port`` (from 1) to ``value`` (volts)."""

    port: Annotated[Int, Range(1, 4096)]
    value: Annotated[Float, Check(math.isfinite, "must be a finite number")]


class AnalogValues(Payload):
    """0x3609 AOUT / 0x360B AIN: one value per port (-1: no such port, as for digital IO)."""

    value: list[Float] = Field(default_factory=list)


class IoNames(Payload):
    """0x2F47..0x2F52: names (annotations) of DIN/DOUT/AIN/AOUT ports, 32 entries, "" = unnamed."""

    name: list[Annotated[Str, Check(lambda s: len(s) <= 64, "names are at most 64 characters")]] = Field(
        default_factory=list
    )

    def get(self, port: int) -> str:
        """Name of ``port`` (1-based), "" when unnamed."""
        return self.name[port - 1] if 1 <= port <= len(self.name) else ""

    @classmethod
    def with_name(cls, names: list[str], port: int, text: str) -> "IoNames":
        """A SET payload: ``names`` with ``port`` renamed, padded to the controller's 32 slots."""
        out = list(names) + [""] * max(0, max(IO_NAME_SLOTS, port) - len(names))
        out[port - 1] = text
        return cls(name=out)


__all__ = ["DoutSet", "IoStatus", "AoutSet", "AnalogValues", "IoNames", "IO_NAME_SLOTS"]
