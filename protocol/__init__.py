"""The controller protocol: frames, command catalog, payload models, asyncio client, traces.

Usable on its own from a script; knows nothing of Textual or the pendant UI.
"""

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

__all__ = [
    "DEFAULT_MAX_SEND_LEN",
    "Frame",
    "FrameDecoder",
    "ProtocolError",
    "crc32",
    "decode_payload",
    "encode_frame",
    "parse_hex",
]
