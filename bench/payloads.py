"""Realistic controller payloads for the benches (bench_protocol, bench_models).

Shapes and sizes as a controller sends them (docs/protocol.md, JSON): compact JSON, keys in
sorted order, doubles with up to 12 decimals and whole ones as ``1.0``, raw UTF-8 Chinese text, a
trailing newline. Frames of about 50 to 2000 bytes: positions and motor arrays (the 10 Hz polls),
IO levels, messages and IO names in Chinese, job lists, global points.
"""

from __future__ import annotations

import json
import random

from protocol.catalog import CATALOG

C = CATALOG.code


def controller_bytes(payload) -> bytes:
    """DATA as a real controller writes it (jsoncpp FastWriter style)."""
    return (json.dumps(payload, separators=(",", ":"), sort_keys=True, ensure_ascii=False) + "\n").encode("utf-8")


def _d(rnd: random.Random, lo: float, hi: float) -> float:
    return round(rnd.uniform(lo, hi), 12)


def realistic(seed: int = 0) -> list[tuple[str, int, dict]]:
    """(label, command word, payload) for each kind, 50-2000 bytes of DATA each."""
    rnd = random.Random(seed)
    cn = "伺服未就绪急停按钮已按下请检查安全回路焊接电流过大气压不足夹爪未闭合第轴超出软限位"
    names = ["夹爪闭合", "夹爪打开", "工件到位", "安全门", "气压正常", "焊机就绪", "急停", "料盘满"]
    out: list[tuple[str, int, dict]] = [
        ("servo status", C("SERVO_STATUS_RESPOND"), {"robot": 1, "status": 1}),
        ("position (7 axes)", C("CURRENTPOS_RESPOND"),
         {"configuration": 0, "coord": 1, "pos": [_d(rnd, -900, 900) for _ in range(7)], "robot": 1}),
        ("motor torque", C("CURRENTTORQ_RESPON"),
         {"maxTorq": [300.0] * 6, "robot": 1, "theoTorq": [_d(rnd, -50, 50) for _ in range(6)],
          "torq": [_d(rnd, -50, 50) for _ in range(6)]}),
        ("DIN levels x64", C("GPIO_DIN_RESPOND"), {"status": [float(rnd.choice((0, 1))) for _ in range(64)]}),
        ("error message (zh)", C("ERROR_CODE"),
         {"code": 4011, "data": "机器人1：" + cn[: rnd.randrange(20, 40)] + "（代码4011）", "kind": 2, "robot": 1}),
        ("DOUT names (zh) x32", C("DOUT_ANNOTATION_NAME_RESPOND"),
         {"name": [f"{rnd.choice(names)}{i}" if i % 3 else "" for i in range(32)]}),
        ("job list x10", C("JOBFILE_LIST_RESPOND"),
         {"jobfilelist": [{"MD5": "%032x" % rnd.getrandbits(128), "name": f"焊接{i:02d}_工位A.JBR"} for i in range(10)],
          "listnum": 10, "robot": 1}),
        ("global points x14", C("GLOBAL_ALLPOSITION_RESPOUND"),
         {"globalPosition": {f"GP{i:04d}": [_d(rnd, -900, 900) for _ in range(7)] for i in range(14)},
          "note": {f"GP{i:04d}": "取料点" for i in range(0, 14, 4)}, "robot": 1}),
    ]
    for label, _, payload in out:
        n = len(controller_bytes(payload))
        assert n <= 2000, (label, n)
    return out
