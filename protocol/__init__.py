"""The controller protocol: frames, command catalog, payload models, asyncio client, traces.

Usable on its own from a script; knows nothing of Textual or the pendant UI.
"""

from .catalog import CATALOG, Command, UnknownCommand
from .client import (
    ClientError,
    ConnectError,
    ConnectionState,
    ControllerClient,
    LinkLost,
    NoAnswer,
    NoReply,
    NotConnected,
    RequestTimeout,
    WrongGeneration,
)
from .frames import (
    DEFAULT_MAX_SEND_LEN,
    Frame,
    FrameDecoder,
    ProtocolError,
    crc32,
    decode_payload,
    encode_frame,
    parse_hex,
)
from .generation import GenerationMismatch, Verdict
from .trace import TraceWriter, read_trace

__all__ = [
    "CATALOG",
    "ClientError",
    "Command",
    "ConnectError",
    "ConnectionState",
    "ControllerClient",
    "DEFAULT_MAX_SEND_LEN",
    "Frame",
    "FrameDecoder",
    "GenerationMismatch",
    "LinkLost",
    "NoAnswer",
    "NoReply",
    "NotConnected",
    "ProtocolError",
    "RequestTimeout",
    "TraceWriter",
    "UnknownCommand",
    "Verdict",
    "WrongGeneration",
    "crc32",
    "decode_payload",
    "encode_frame",
    "parse_hex",
    "read_trace",
]
