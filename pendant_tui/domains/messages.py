"""The messages domain: controller messages (0x2B01 prompts, the error/warning/info words), the
current alarms (errors since the last fault reset), the teach box plug pushes, fault reset.

``store.messages`` is this domain; it also reads as the list of every message, oldest first
(``len(store.messages)``, ``store.messages[-1]``, iteration), capped at ``MAX_KEPT``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator

from protocol.catalog import CATALOG

from .base import C, Domain, first, num

MAX_KEPT = 5000  # past this the oldest DROP_AT_ONCE go (one slice, not one per message)
DROP_AT_ONCE = 1000
MAX_ALARMS = 50


@dataclass
class ControllerMessage:
    time: float  # epoch seconds (local clock, when received)
    severity: str  # "error" | "warning" | "info"
    text: str
    code: int | None = None  # controller error code, when it gave one
    robot: int | None = None
    command: int = 0  # the command word it came in on
    source: str = ""  # catalog name of that word
    payload: Any = None


@dataclass
class MessagesState:
    alarms: list[ControllerMessage] = field(default_factory=list)  # errors since the last fault reset
    teach_box_plugged: bool | None = None


MessageListener = Callable[[ControllerMessage], None]

#: word name -> severity of the plain message words (payload ``{code, data...}``)
_SEVERITY = (
    ("ERROR_CODE", "error"),
    ("WARING_CODE", "warning"),
    ("INFO_CODE", "info"),
    ("SEVERO_ERROR", "error"),
    ("ROBOT_ERROR", "error"),
    ("CONTROLLER_ERROR", "error"),
    ("MEMORY_ERROR", "error"),
    ("WARING_TYPE", "warning"),
    ("INFO_TYPE", "info"),
    ("ENCODER_UNDERVOL_RESPOND", "warning"),
)


class MessagesDomain(Domain):
    NAME = "messages"
    STATE = MessagesState

    def __init__(self, core) -> None:
        super().__init__(core)
        self.log: list[ControllerMessage] = []  # every message, oldest first
        self._listeners: list[MessageListener] = []

    # ---------------------------------------------------------------- the list of messages
    def __len__(self) -> int:
        return len(self.log)

    def __getitem__(self, i):
        return self.log[i]

    def __iter__(self) -> Iterator[ControllerMessage]:
        return iter(self.log)

    def on_message(self, callback: MessageListener) -> Callable[[], None]:
        """``callback(ControllerMessage)`` for every controller message. Returns an unsubscribe."""
        self._listeners.append(callback)
        return lambda: self._listeners.remove(callback) if callback in self._listeners else None

    # ---------------------------------------------------------------- inbound
    def handlers(self):
        h = {}

        def prompt(p, code, raw):
            kind = num(p.get("kind"), default=0)
            sev = {0: "info", 1: "warning", 2: "error", 3: "error"}.get(kind, "info")
            self.add(sev, text_of(p, raw), code, p, err_code=None)

        h[C("MESSAGE_PROMPT")] = prompt
        for name, sev in _SEVERITY:
            code = CATALOG.find(name)
            if code is not None:
                h[code.code] = (lambda s: lambda p, c, raw: self.add(s, text_of(p, raw), c, p, err_code=num(p.get("code"))))(sev)

        def teachbox(plugged: bool):
            def fn(p, c, raw):
                self.set("teach_box_plugged", plugged)
                from ..i18n import t

                self.add("info" if plugged else "warning", text_of(p, raw) or t("msg.teachbox_in" if plugged else "msg.teachbox_out"), c, p, err_code=None)

            return fn

        h[C("TEACHBOX_STATE_RECV")] = teachbox(False)
        h[C("TEACHBOX_RECONNECT")] = teachbox(True)

        def fault_reset_reply(p, _c, _r):
            self.set("alarms", [])

        h[C("FAULT_RESET_RESPOND")] = fault_reset_reply
        return h

    def add(self, severity: str, text: str, command: int, payload: Any, err_code: int | None) -> ControllerMessage:
        """Record one controller message: the list, the alarms (errors), the listeners."""
        msg = ControllerMessage(
            time=time.time(),
            severity=severity,
            text=text,
            code=err_code,
            robot=num(payload.get("robot")) if isinstance(payload, dict) else None,
            command=command,
            source=CATALOG.name(command),
            payload=payload,
        )
        self.log.append(msg)
        if len(self.log) > MAX_KEPT:
            del self.log[:DROP_AT_ONCE]
        if severity == "error":
            self.set("alarms", [*self.state.alarms, msg][-MAX_ALARMS:])
        self.touch("messages")
        for cb in list(self._listeners):
            try:
                cb(msg)
            except Exception:  # a broken listener must not break the link
                pass
        return msg

    # ---------------------------------------------------------------- intents
    def reset_faults(self) -> bool:
        ok = self.queue("FAULT_RESET", {"robot": self.robot})
        if ok:
            self.set("alarms", [])
            self.flush()
        return ok


def text_of(p: dict, raw: Any) -> str:
    """The readable text of a message payload (controllers name the field several ways)."""
    if p:
        v = first(p, "data", "text", "msg", "message", "info")
        if isinstance(v, str) and v:
            return v
        if v is not None:
            return str(v)
        return ", ".join(f"{k}={v}" for k, v in p.items())
    if isinstance(raw, (bytes, bytearray)):
        return raw.decode("utf-8", "replace")
    return "" if raw is None else str(raw)
