#!/usr/bin/env python3
"""Extract the spec's example JSON per command word into pendant_tui/simulator/defaults.json.

The simulator's parameter store answers an INQUIRE it has nothing stored for with these examples.
The spec's examples are often not JSON (comments, ``"robot"=1``, missing commas, full-width
punctuation, ``……`` ellipses, placeholders): this script repairs what it can and reports the rest.

    python tools/gen_sim_defaults.py --spec SPEC [--report]

SPEC is the vendor's protocol specification (a text file, not part of this repository); without
``--spec`` it is taken from the ``PENDANT_SPEC`` environment variable.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "pendant_tui" / "simulator" / "defaults.json"
SPEC_ENV = "PENDANT_SPEC"  # where the specification is when --spec is not given

# a command word at the start of a line, or after a label ("查询：0x50A2 OPERATE_PARAM_INQUIRE"), followed
# by its name or nothing; "同 0x3B01" (same as ...) is an alias, not a header
_HEADER_START = re.compile(r"^\s*\*?\s*0[xX]([0-9A-Fa-f]{4})\b")
_HEADER_MID = re.compile(r"[\s:：*]0[xX]([0-9A-Fa-f]{4})\b(?=\s*[A-Za-z_]|\s*$)")


class _Header:
    @staticmethod
    def match(line: str):
        if "同" in line or line.lstrip().startswith('"'):
            return None
        return _HEADER_START.match(line) or _HEADER_MID.search(line)


HEADER = _Header()
ALIAS = re.compile(r"(?:同|data\s*[:：]\s*同)\s*(?:设置|0[xX]([0-9A-Fa-f]{4}))")

#: Hand fixes for examples that matter and cannot be repaired mechanically.
OVERRIDES: dict[str, object] = {
    "0x5533": {"absolutepath": ["/job/R1/", "/job/R2/", "/job/R3/", "/job/R4/"], "jobfilenum": [0, 0, 0, 0]},
    "0x2A0B": {"robot": 1, "motorOverload": [0.0] * 6, "motorOverloadSync": []},
    "0x5508": {"filenum": 0, "filelist": []},
    "0x2606": {"AxisNum": 1, "MaxSpeed": 30.0, "MaxAcc": 120.0},
    "0x2C03": {"robot": 1, "jobFile": [{"name": "", "times": 1} for _ in range(10)], "remoteDefaultSpeed": 15},
    "0x3504": {"robot": 1, "jobname": "", "num": 0},
}


def strip_comment(line: str) -> str:
    out = []
    in_str = False
    i = 0
    while i < len(line):
        ch = line[i]
        if ch == '"':
            in_str = not in_str
        if not in_str and line.startswith("//", i):
            break
        out.append(ch)
        i += 1
    return "".join(out)


def fix_value(line: str) -> str:
    """``"key":<not JSON>`` -> the first number/boolean/string in it, else an empty string."""
    m = re.match(r'^("[^"]*"\s*:)\s*(.*?)\s*(,?)$', line)
    if not m:
        return line
    key, val, comma = m.groups()
    if not val or val[0] in "{[":
        return line
    try:
        json.loads(val)
        return line
    except ValueError:
        pass
    for pattern in (r'^-?\d+(?:\.\d+)?', r"^(?:true|false|null)", r'^"[^"]*"'):
        mm = re.match(pattern, val)
        if mm:
            return f"{key}{mm.group(0)}{comma}"
    return f'{key}""{comma}'


def repair(block: str) -> str:
    text = block
    for a, b in (("“", '"'), ("”", '"'), ("：", ":"), ("，", ","), ("；", ";"), ("\u3001", ""), ("\t", " "),
                 ("’", "'"), ("‘", "'"), ("｛", "{"), ("｝", "}")):
        text = text.replace(a, b)
    lines = []
    for raw in text.splitlines():
        raw = re.sub(r'^(\s*)"([A-Za-z_][A-Za-z0-9_]*):', r'\1"\2":', raw)  # "coord:0 (missing quote)
        line = strip_comment(raw).strip()
        if not line or "……" in line or line in ("...", "........") or re.fullmatch(r"\.{2,}", line):
            continue
        if "->toJson" in line or "toJson()" in line:
            continue
        line = re.sub(r'("[^"]*")\s*=\s*', r"\1:", line)  # "robot"=1
        line = re.sub(r"^([A-Za-z_][A-Za-z0-9_]*)\s*[:=]\s*", r'"\1":', line)  # bare key
        line = re.sub(r";\s*$", ",", line)
        line = re.sub(r'^"([^"]*)\s*:\s*(\d)', r'"\1":\2', line)  # "coord:0 (missing quote)
        line = line.replace("True", "true").replace("False", "false")
        line = re.sub(r",?\s*\.{2,}\s*(?=[\]}])", "", line)  # [1, 2, ...]
        if line in ('""', '"",'):
            continue
        line = fix_value(line)
        lines.append(line)
    # commas between consecutive values
    fixed = []
    for i, line in enumerate(lines):
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if fixed and line and line[0] in '"{[' and fixed[-1] and fixed[-1][-1] not in ",{[:":
            fixed[-1] += ","
        fixed.append(line)
        del nxt
    text = "\n".join(fixed)
    text = re.sub(r",\s*([}\]])", r"\1", text)  # trailing commas
    text = re.sub(r"\bture\b", "true", text)
    # "key":"a"/"b" alternatives -> first
    text = re.sub(r'("[^"]*")\s*/\s*"[^"]*"', r"\1", text)
    text = re.sub(r":\s*true\s*/\s*false", ":false", text)
    text = re.sub(r":\s*(-?\d+(?:\.\d+)?)\s*-\s*\d+(?:\.\d+)?", r":\1", text)  # "robot":1-4
    return text


def blocks(lines: list[str]):
    """Yield (code, json_text or None, alias_code or None) for each command header with an example."""
    current = None
    i = 0
    n = len(lines)
    while i < n:
        line = lines[i]
        m = HEADER.match(line)
        if m:
            current = m.group(1).upper()
            alias = None
            j = i + 1
            # scan ahead to the first brace or the next header
            while j < n and not HEADER.match(lines[j]) and j < i + 6:
                a = ALIAS.search(lines[j])
                if a:
                    alias = a.group(1).upper() if a.group(1) else "SET"
                if "{" in lines[j]:
                    break
                j += 1
            a = ALIAS.search(line)
            if a:
                alias = a.group(1).upper() if a.group(1) else "SET"
            if j < n and "{" in lines[j] and not HEADER.match(lines[j]):
                depth = 0
                buf = []
                k = j
                while k < n:
                    seg = strip_comment(lines[k])
                    buf.append(lines[k])
                    depth += seg.count("{") + seg.count("[") - seg.count("}") - seg.count("]")
                    if depth <= 0 and ("}" in seg or "]" in seg):
                        break
                    if k > j and HEADER.match(lines[k]):
                        buf.pop()
                        break
                    k += 1
                text = "\n".join(buf)
                text = text[text.index("{"):]
                yield current, text, alias
                i = k + 1
                continue
            if alias:
                yield current, None, alias
        i += 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", type=Path, default=os.environ.get(SPEC_ENV) or None,
                    help=f"the protocol specification (text); default ${SPEC_ENV}")
    ap.add_argument("--report", action="store_true", help="list examples that could not be parsed")
    ap.add_argument("--out", type=Path, default=OUT, help="where to write (default: the simulator's defaults.json)")
    args = ap.parse_args(argv)
    if args.spec is None:
        print(f"gen_sim_defaults: no spec given: pass --spec PATH or set {SPEC_ENV}", file=sys.stderr)
        return 2
    spec = Path(args.spec).expanduser()
    if not spec.is_file():
        print(f"gen_sim_defaults: spec not found: {spec}", file=sys.stderr)
        return 2
    lines = spec.read_text("utf-8").splitlines()
    # the appendix (a table of codes) starts where headers are tab-indented bare codes; examples are above it
    examples: dict[str, object] = {}
    aliases: dict[str, str] = {}
    failed: dict[str, str] = {}
    for code, text, alias in blocks(lines):
        key = f"0x{code}"
        if text is not None:
            try:
                value = json.loads(repair(text))
            except ValueError as exc:
                failed.setdefault(key, f"{exc}")
            else:
                if key not in examples:
                    examples[key] = value
                failed.pop(key, None)
        if alias:
            aliases[key] = alias
    for key, alias in aliases.items():
        if key in examples:
            continue
        src = f"0x{alias}" if alias != "SET" else f"0x{int(key, 16) - 2:04X}"
        if src in examples:
            examples[key] = examples[src]
    for key, value in OVERRIDES.items():
        examples[key] = value
        failed.pop(key, None)
    doc = {
        "_comment": "Generated by tools/gen_sim_defaults.py from the protocol specification: its example JSON per "
                    "command word, repaired. Do not edit by hand; add hand fixes to OVERRIDES in the script.",
        "examples": dict(sorted(examples.items())),
    }
    args.out.write_text(json.dumps(doc, ensure_ascii=False, indent=1, sort_keys=False) + "\n", "utf-8")
    print(f"{len(examples)} examples written to {args.out}; {len(failed)} could not be parsed")
    if args.report:
        for key, why in sorted(failed.items()):
            print(f"  {key}: {why}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
