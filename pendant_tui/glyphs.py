"""Every symbol the pendant draws, in Unicode and in plain ASCII, in one table.

A text console (``TERM=linux``, a VT, a serial line) or a locale that is not UTF-8 cannot show
``●``, ``░``, ``▏``, ``✖``, ``⚠``: it gets the ASCII column instead. Pages and widgets take their
symbols from here (``g("conn.lost")``), never as literals, so both columns stay complete.
Each ASCII symbol takes as many terminal cells as its Unicode one: layouts do not move.

The choice: config ``glyphs = "auto" | "unicode" | "ascii"`` (auto: from TERM and the locale),
made once at start by :func:`configure`.
"""

from __future__ import annotations

import os
from typing import Mapping

#: name -> (unicode, ascii)
GLYPHS: dict[str, tuple[str, str]] = {
    # link state in the status bar
    "conn.connected": ("●", "*"),
    "conn.syncing": ("◐", "~"),
    "conn.connecting": ("○", "o"),
    "conn.lost": ("✖", "x"),
    "alarm": ("⚠", "!"),  # before an alarm count / an alarm line
    "sep": ("│", "|"),  # between status items
    "ellipsis": ("…", "~"),  # a cut text
    "none": ("—", "-"),  # no value (no line number)
    "times": ("×", "x"),  # a repeated toast: "×3"
    "io.on": ("●", "#"),  # a digital port that is ON (the word ON follows)
    "io.off": ("○", "."),
    "io.absent": ("·", " "),  # a port the controller does not have (-1)
    "io.pending": ("→", ">"),  # a write not read back yet
    "io.refused": ("✖", "x"),  # a write the controller did not take
    # bars: 0..8 eighths of a cell, then the empty part of a bar and a sparkline's 0..8 levels
    "bar.eighths": (" ▏▎▍▌▋▊▉█", "   ---==#"),
    "bar.empty": ("░", "."),
    "spark": (" ▁▂▃▄▅▆▇█", " _..--=*#"),
    # the jog page: soft-limit rail and its marker, motion arrows, the joint unit
    "rail": ("─", "-"),
    "marker": ("●", "o"),
    "arrow.plus": ("▶", ">"),
    "arrow.minus": ("◀", "<"),
    "deg": ("°", "d"),
    # message kinds
    "kind.error": ("✖", "x"),
    "kind.warning": ("▲", "!"),
    "kind.info": ("●", "i"),
    "kind.link": ("⇄", "~"),
    # an IO port's name after its number (English; Chinese text has its own 「」)
    "quote.open": ("«", '"'),
    "quote.close": ("»", '"'),
    # the Programs page's job list
    "job.running": ("▶", ">"),
    "job.main": ("★", "*"),
    # Textual's own: the command palette's search icon (two cells)
    "search": ("🔎", "> "),
}

MODES = ("auto", "unicode", "ascii")
#: Terminals that draw only their own small character set, whatever the locale says.
ASCII_TERMS = ("linux", "dumb", "vt52", "vt100", "vt102", "vt220", "vt320", "cons25", "ansi", "pcansi")

_ascii = False


def unicode_ok(env: Mapping[str, str] | None = None) -> bool:
    """Can this terminal show the Unicode column? (TERM, then the locale's character set.)"""
    env = os.environ if env is None else env
    term = (env.get("TERM") or "").lower()
    if term in ASCII_TERMS or term.startswith(("vt1", "vt2", "vt3")):
        return False
    # The first locale variable set decides (POSIX order); none set is the C locale.
    loc = next((env[k] for k in ("LC_ALL", "LC_CTYPE", "LANG") if env.get(k)), "C")
    codeset = loc.split(".", 1)[1].split("@", 1)[0] if "." in loc else ""
    return codeset.replace("-", "").lower() == "utf8"


def configure(setting: str = "auto", env: Mapping[str, str] | None = None) -> str:
    """Choose the column once at start; returns "unicode" or "ascii"."""
    global _ascii
    if setting not in MODES:
        raise ValueError(f'glyphs must be one of {", ".join(MODES)}, not {setting!r}')
    _ascii = setting == "ascii" or (setting == "auto" and not unicode_ok(env))
    return mode()


def mode() -> str:
    return "ascii" if _ascii else "unicode"


def g(name: str) -> str:
    """The symbol ``name`` in the chosen column."""
    pair = GLYPHS[name]
    return pair[1] if _ascii else pair[0]
