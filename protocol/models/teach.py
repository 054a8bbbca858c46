"""The motion parameters of a taught line (the program editor's ``l`` form and its line form).

Not a wire payload of its own: ``TeachMotion.strict(...)`` checks what the operator typed, and
``instruction(point)`` builds the motion instruction (``Instruction.move``) that 0x3121 / 0x3122
carry. ``kind`` is the instruction type number (MOVJ 1, MOVL 2, MOVC 3); ``speed`` is % for MOVJ
and mm/s for MOVL/MOVC.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import model_validator

from .base import Float, Int, OneOf, Payload, Range, field_error
from .instructions import NAMES, TYPES, Instruction

TEACH_KINDS = ("MOVJ", "MOVL", "MOVC")


class TeachMotion(Payload):
    kind: Annotated[Int, OneOf(*(TYPES[k] for k in TEACH_KINDS))] = TYPES["MOVJ"]
    speed: Annotated[Float, Range(0.1, 10000)] = 10
    pl: Annotated[Float, Range(0, 5)] = 0
    acc: Annotated[Float, Range(1, 100)] = 10
    dec: Annotated[Float, Range(1, 100)] = 10

    @model_validator(mode="after")
    def _joint_speed(self):
        if self.kind == TYPES["MOVJ"] and not 1 <= self.speed <= 100:
            raise field_error("speed", "MOVJ speed is 1..100 %")
        return self

    @property
    def name(self) -> str:
        return NAMES[self.kind]

    def instruction(self, point: str) -> Instruction:
        return Instruction.move(self.name, point, self.speed, acc=self.acc, dec=self.dec, pl=self.pl)

    @classmethod
    def of(cls, ins: Instruction) -> dict:
        """The form's values for a motion instruction (its type, speed, PL, ACC, DEC)."""
        def data(p, default):
            return p.data if p is not None and not p.varname else default

        kind = ins.type if ins.name in TEACH_KINDS else TYPES["MOVJ"]
        return {"kind": kind, "speed": data(ins.ParaV, 10), "pl": data(ins.ParaPL, 0),
                "acc": data(ins.ParaACC, 10), "dec": data(ins.ParaDEC, 10)}


__all__ = ["TEACH_KINDS", "TeachMotion"]
