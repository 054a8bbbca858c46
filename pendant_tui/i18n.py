"""UI strings in English and Chinese. Every text the operator sees goes through ``t()``.

``t("servo.running")`` -> "Running" / "运行". Unknown ids come back as the id itself (visible,
never a crash); ``{name}`` placeholders are filled from keyword arguments.
"""

from __future__ import annotations

_LANG = "en"
LANGUAGES = ("en", "zh")

STRINGS: dict[str, tuple[str, str]] = {
    # app / pages
    "app.title": ("Teach pendant", "示教器"),
    "page.status": ("Status", "状态"),
    "page.jog": ("Jog", "点动"),
    "page.messages": ("Messages", "消息"),
    "page.editor": ("Program editor", "程序编辑"),
    "page.io": ("IO", "IO"),
    "page.unavailable": ("This page is not available yet.", "此页面尚不可用。"),
    "page.open": ("Open the {page} page", "打开{page}页面"),
    "palette.page_action": ("{page}: {action}", "{page}：{action}"),
    "term.too_small": (
        "The terminal is too small: {cols}x{rows}. The pendant needs at least {min_cols}x{min_rows}: make the window larger. Space still stops all motion.",
        "终端太小：{cols}x{rows}。示教器至少需要 {min_cols}x{min_rows}：请放大窗口。空格键仍可停止所有运动。",
    ),
    # connection
    "conn.connecting": ("Connecting", "连接中"),
    "conn.connected": ("Connected", "已连接"),
    "conn.syncing": ("Syncing", "同步中"),
    "conn.lost": ("Link lost", "连接断开"),
    "conn.none": ("Not connected", "未连接"),
    "conn.reconnecting": ("Reconnecting", "重连中"),
    "conn.closed": ("Closed", "已关闭"),
    "conn.simulator": ("simulator", "仿真器"),
    "conn.banner.lost": (
        "Link to the controller lost: {detail}. Values shown are stale. Reconnecting in {secs} s - press {key} to retry now.",
        "与控制器的连接断开：{detail}。显示的数值已过期。{secs} 秒后重连 - 按 {key} 立即重试。",
    ),
    "conn.banner.connecting": ("Connecting to {target}...", "正在连接 {target}..."),
    "conn.banner.syncing": ("Connected to {target}; reading the controller state...", "已连接 {target}；正在读取控制器状态..."),
    "conn.no_answer": ("Connected, no answer", "已连接，无应答"),
    "conn.banner.no_answer": (
        "Connected to {target}, but no answer from the controller (is this its command port?). Values are not live. Giving up in {secs} s.",
        "已连接 {target}，但控制器无应答（是否为命令端口？）。数值并非实时。{secs} 秒后放弃。",
    ),
    "conn.detail.no_answer": (
        "connected, but no answer from the controller in {secs} s (is this its command port?)",
        "已连接，但控制器 {secs} 秒内无应答（是否为命令端口？）",
    ),
    "conn.banner.failed": (
        "Not connected: {detail}. Retrying in {secs} s - press {key} to retry now.",
        "未连接：{detail}。{secs} 秒后重试 - 按 {key} 立即重试。",
    ),
    # a controller that does not speak RTL-22.07 (protocol.generation): nothing else was sent to it
    "conn.generation": ("Wrong protocol", "协议不符"),
    "conn.banner.generation": (
        "Not connected: {what}; this pendant speaks RTL-22.07; nothing but the version queries was sent. "
        "No automatic retry - press {key} to try again.",
        "未连接：{what}；本示教器使用 RTL-22.07 协议；除版本查询外未发送任何指令。不会自动重试 - 按 {key} 再试。",
    ),
    "gen.24.03": ("RTL-24.03 controller, version {version}", "RTL-24.03 控制器，版本 {version}"),
    "gen.version": (
        "controller of another protocol generation ({named}), version {version}",
        "其他协议版本（{named}）的控制器，版本 {version}",
    ),
    "gen.rejected": (
        "unrecognised controller: it rejected the RTL-22.07 version query 0x3402 as an unknown command",
        "无法识别的控制器：它把 RTL-22.07 版本查询 0x3402 当作不存在的指令",
    ),
    "gen.no-version": (
        "unrecognised controller: it answered neither version query",
        "无法识别的控制器：两个版本查询均无回应",
    ),
    "conn.restored": ("Connection restored; controller state re-read.", "连接已恢复；已重新读取控制器状态。"),
    "conn.banner.silent": (
        "Connected to {target}, but the controller has not answered for {secs} s. Values shown are not live; jogging is stopped.",
        "已连接 {target}，但控制器已 {secs} 秒无应答。显示的数值不是实时的；点动已停止。",
    ),
    "conn.banner.frozen": (
        "Connected to {target}, but its positions stopped changing while its motors turn. Values shown are not live; jogging is stopped.",
        "已连接 {target}，但电机转动时位置不再变化。显示的数值不是实时的；点动已停止。",
    ),
    "conn.stale": ("stale", "过期"),
    "conn.retry.connected": ("Already connected to {target}: nothing to reconnect.", "已连接到 {target}：无需重连。"),
    "conn.retry.busy": ("Connecting to {target} right now.", "正在连接 {target}。"),
    # status bar labels
    "sb.robot": ("Robot", "机器人"),
    "sb.mode": ("Mode", "模式"),
    "sb.servo": ("Servo", "伺服"),
    "sb.deadman": ("Deadman", "使能"),
    "sb.program": ("Program", "程序"),
    "sb.speed": ("Speed", "速度"),
    "sb.frame": ("Frame", "坐标"),
    "sb.tool": ("Tool", "工具"),
    "sb.user": ("User", "用户"),
    "sb.alarms": ("{n} alarm(s)", "{n} 个报警"),
    "sb.no_alarms": ("No alarms", "无报警"),
    "alarm.line.title": ("Alarm", "报警"),
    "alarm.line.more": ("(+{n} more)", "（另有 {n} 条）"),
    "sb.alarms_unknown": ("Alarms ?", "报警 ?"),
    "sb.unknown": ("?", "?"),
    # values
    "mode.0": ("Teach", "示教"),
    "mode.1": ("Remote", "远程"),
    "mode.2": ("Run", "运行"),
    "servo.0": ("Stop", "停止"),
    "servo.1": ("Ready", "就绪"),
    "servo.2": ("Error", "错误"),
    "servo.3": ("Running", "运行"),
    "deadman.0": ("Off", "断开"),
    "deadman.1": ("On", "接通"),
    "run.0": ("Stopped", "停止"),
    "run.1": ("Paused", "暂停"),
    "run.2": ("Running", "运行"),
    "run.home": ("Moving home", "正在回零"),  # a direct move, not a program run
    "coord.0": ("Joint", "关节"),
    "coord.1": ("Cartesian", "直角"),
    "coord.2": ("Tool", "工具"),
    "coord.3": ("User", "用户"),
    "speed.inch": ("inch {step}", "微动 {step}"),
    # severities
    "sev.info": ("Info", "信息"),
    "sev.warning": ("Warning", "警告"),
    "sev.error": ("Error", "错误"),
    "msg.teachbox_out": ("Controller reports the teach box unplugged.", "控制器报告示教盒已拔出。"),
    "msg.teachbox_in": ("Controller reports the teach box plugged in again.", "控制器报告示教盒已重新插入。"),
    # actions (footer / palette)
    "act.stop": ("STOP all motion", "停止所有运动"),
    "act.stop.short": ("STOP", "停止"),
    "act.quit": ("Quit (stops motion first)", "退出（先停止运动）"),
    "act.quit.short": ("Quit", "退出"),
    "act.retry": ("Reconnect to the controller now", "立即重新连接控制器"),
    "act.retry.short": ("Reconnect", "重连"),
    "act.frame": ("Cycle coordinate frame (joint, Cartesian, tool, user)", "切换坐标系（关节、直角、工具、用户）"),
    "act.frame.short": ("Frame", "坐标"),
    "act.speed_up": ("Jog speed up (inching steps, then %)", "点动速度加（微动档，然后百分比）"),
    "act.speed_up.short": ("Speed+", "速度+"),
    "act.speed_down": ("Jog speed down (towards inching)", "点动速度减（至微动档）"),
    "act.speed_down.short": ("Speed-", "速度-"),
    "act.tool_next": ("Select next tool number", "选择下一个工具号"),
    "act.tool_next.short": ("Tool+", "工具+"),
    "act.tool_prev": ("Select previous tool number", "选择上一个工具号"),
    "act.user_next": ("Select next user frame", "选择下一个用户坐标"),
    "act.user_next.short": ("User+", "用户+"),
    "act.user_prev": ("Select previous user frame", "选择上一个用户坐标"),
    "act.mode": ("Teach mode (does nothing when already in teach mode)", "示教模式（已在示教模式时不操作）"),
    "act.mode.short": ("Teach", "示教"),
    "act.run": ("Switch to run mode (asks first)", "切换到运行模式（先确认）"),
    "act.run.short": ("Run mode", "运行模式"),
    "act.remote": ("Switch to remote mode (asks first)", "切换到远程模式（先确认）"),
    "act.teach": ("Switch to teach mode", "切换到示教模式"),
    "act.teach.short": ("Teach", "示教"),
    "act.servo": ("Servo ready (does nothing when already ready or running)", "伺服就绪（已就绪或运行时不操作）"),
    "act.servo.short": ("Servo ready", "伺服就绪"),
    "act.servo_off": ("Servo off", "伺服停止"),
    "act.servo_off.short": ("Servo off", "伺服停"),
    "act.deadman": ("Deadman on (does nothing when already on)", "使能接通（已接通时不操作）"),
    "act.deadman.short": ("Deadman on", "使能接通"),
    "act.deadman_off": ("Deadman off", "使能断开"),
    "act.deadman_off.short": ("Deadman off", "使能断开"),
    "act.reset": ("Reset faults", "复位故障"),
    "act.reset.short": ("Reset", "复位"),
    "act.home": ("Go home (asks first)", "回零（先确认）"),
    "act.home.short": ("Home", "回零"),
    "act.calibrate": ("Calibrate key repeat (hold a key for two seconds)", "校准按键重复（按住一个键两秒）"),
    "act.calibrate.short": ("Calibrate", "校准"),
    "act.language": ("Switch language (English / Chinese)", "切换语言（英文 / 中文）"),
    "act.robot_next": ("Select next robot", "选择下一个机器人"),
    "act.palette.short": ("palette", "命令"),
    # jog page
    "jog.title": ("Jog", "点动"),
    "jog.axis": ("Axis", "轴"),
    "jog.value": ("Value", "数值"),
    "jog.limits": ("Soft limits", "软限位"),
    "jog.keys": ("Keys", "按键"),
    "jog.moving": ("moving", "运动中"),
    "jog.mode.continuous": ("continuous", "连续"),
    "jog.mode.inching": ("one step per press", "每按一次一步"),
    "jog.jogging": ("Jogging: let go of the key to stop. Space stops everything.", "点动中：松开按键即停止。空格键停止所有运动。"),
    "jog.ready": ("Ready to jog: hold an axis key.", "可以点动：按住轴键。"),
    "jog.state.idle": ("idle", "空闲"),
    "jog.state.armed": ("armed - keep holding", "已准备 - 继续按住"),
    "jog.state.moving": ("MOVING {axis} {dir}", "运动中 {axis} {dir}"),
    "jog.state.inching": ("inching step {axis} {dir}", "微动一步 {axis} {dir}"),
    "jog.state.latched": ("STOPPED - release all keys", "已停止 - 松开所有按键"),
    "why.wrong_generation": (
        "Cannot jog: the controller does not speak RTL-22.07; nothing was sent to it. Press {key} to ask again.",
        "无法点动：控制器不使用 RTL-22.07 协议；未向其发送任何指令。按 {key} 再次询问。",
    ),
    "why.disconnected": ("Cannot jog: not connected to the controller. Press {key} to reconnect.", "无法点动：未连接控制器。按 {key} 重连。"),
    "why.syncing": ("Cannot jog: still reading the controller state.", "无法点动：正在读取控制器状态。"),
    "why.no_answer": ("Cannot jog: connected, but no answer from the controller.", "无法点动：已连接，但控制器无应答。"),
    "why.not_teach": ("Cannot jog: not in teach mode. Press {key} to switch to teach mode.", "无法点动：不在示教模式。按 {key} 切换到示教模式。"),
    "why.servo_error": ("Cannot jog: servo error. Press {key} to reset faults.", "无法点动：伺服错误。按 {key} 复位故障。"),
    "why.servo_stop": ("Cannot jog: servo is stopped. Press {key} for servo ready.", "无法点动：伺服停止。按 {key} 伺服就绪。"),
    "key.on_page": ("{key} on the {page} page ({fkey})", "{page}页面（{fkey}）的 {key}"),
    "why.deadman_off": ("Cannot jog: deadman is off. Press {key} to enable the deadman.", "无法点动：使能开关断开。按 {key} 接通使能。"),
    "why.servo_not_running": ("Cannot jog: servo is not running yet (waiting for the controller).", "无法点动：伺服尚未运行（等待控制器）。"),
    "why.program_running": ("Cannot jog: a program is running. Press {key} to stop it.", "无法点动：程序正在运行。按 {key} 停止。"),
    "why.moving_home": ("Cannot jog: the robot is moving home. Press {key} to stop it.", "无法点动：机器人正在回零。按 {key} 停止。"),
    "why.frozen": (
        "Cannot jog: the positions stopped changing while the controller says the motors turn. Values shown are not live.",
        "无法点动：控制器显示电机在转动，但位置不再变化。显示的数值不是实时的。",
    ),
    "why.silent": ("Cannot jog: no answer from the controller for {secs} s. Values shown are not live.", "无法点动：控制器已 {secs} 秒无应答。显示的数值不是实时的。"),
    "why.no_axis": ("Cannot jog: this robot has no such axis.", "无法点动：机器人没有这个轴。"),
    "why.latched": ("Jog stopped: {reason}. Release all keys to jog again.", "点动已停止：{reason}。松开所有按键后才能再次点动。"),
    "reason.another key": ("another key was pressed", "按下了其他键"),
    "reason.focus lost": ("the window lost focus", "窗口失去焦点"),
    "reason.resize": ("the terminal was resized", "终端大小改变"),
    "reason.screen change": ("the page changed", "页面切换"),
    "reason.stale key event": ("a delayed key event", "按键事件延迟"),
    "reason.burst of key events": ("a burst of buffered key events", "缓冲的按键突发"),
    "reason.disconnected": ("the link was lost", "连接断开"),
    "reason.stop key": ("STOP pressed", "按下停止"),
    "reason.hang-up": ("the terminal hung up", "终端挂断"),
    "reason.quit": ("quitting", "正在退出"),
    "reason.jogging not permitted": ("jogging is no longer permitted", "不再允许点动"),
    "reason.no answer": ("no answer from the controller for {secs} s", "控制器 {secs} 秒无应答"),
    "reason.positions frozen": (
        "the positions stopped changing while the controller says the axis moves",
        "控制器显示轴在运动，但位置不再变化",
    ),
    # bring-up keys: each does what its label says, whatever the state, and says so
    "bring.already_teach": ("Already in teach mode.", "已在示教模式。"),
    "bring.teach_sent": ("Teach mode requested.", "已请求示教模式。"),
    "bring.already_mode": ("Already in {mode} mode.", "已在{mode}模式。"),
    "bring.mode_sent": ("{mode} mode requested.", "已请求{mode}模式。"),
    "bring.mode_kept": ("Mode not changed: still {mode}.", "模式未改变：仍为{mode}。"),
    "bring.already_ready": ("Servo is already ready. Press {key} for deadman on.", "伺服已就绪。按 {key} 接通使能。"),
    "bring.already_running": ("Servo is already running.", "伺服已在运行。"),
    "bring.servo_sent": ("Servo ready requested.", "已请求伺服就绪。"),
    "bring.already_servo_off": ("Servo is already off.", "伺服已停止。"),
    "bring.servo_off_sent": ("Servo off requested.", "已请求伺服停止。"),
    "bring.already_deadman": ("Deadman is already on.", "使能已接通。"),
    "bring.deadman_sent": ("Deadman on requested.", "已请求接通使能。"),
    "bring.already_deadman_off": ("Deadman is already off.", "使能已断开。"),
    "bring.deadman_off_sent": ("Deadman off requested.", "已请求断开使能。"),
    "bring.deadman_needs_teach": ("Deadman on needs teach mode. Press {key} for teach mode first.", "接通使能需要示教模式。请先按 {key} 进入示教模式。"),
    "bring.deadman_needs_servo": ("Deadman on needs servo ready. Press {key} for servo ready first.", "接通使能需要伺服就绪。请先按 {key} 伺服就绪。"),
    "bring.on_off": ("on/off", "开/关"),
    "bring.not_connected": ("Not sent: not connected to the controller.", "未发送：未连接控制器。"),
    "mode.confirm": (
        "Switch from {current} to {mode} mode? Jogging is only possible in teach mode.",
        "从{current}切换到{mode}模式？只有示教模式才能点动。",
    ),
    "jog.moving_home": ("MOVING HOME", "正在回零"),
    "jog.home.confirm": (
        "Move robot {robot} to its home position? It moves on its own: keep clear.",
        "让机器人 {robot} 回到原点？机器人将自动运动：请远离。",
    ),
    "jog.home.sent": ("Go home sent. Press space to stop.", "已发送回零。按空格键停止。"),
    "jog.stopped": ("All motion stopped.", "所有运动已停止。"),
    "jog.denied": ("{why}", "{why}"),
    # calibration
    "cal.title": ("Key-repeat calibration", "按键重复校准"),
    "cal.prompt": (
        "Hold any letter key (for example x) for three seconds, then release it. Nothing moves during calibration. Esc cancels.",
        "按住任意字母键（例如 x）三秒钟然后松开。校准期间机器人不会运动。Esc 取消。",
    ),
    "cal.progress": ("Measuring... {n} key events", "测量中... {n} 个按键事件"),
    "cal.result": (
        "Initial delay {delay} ms, repeat every {interval} ms. Jog timeouts: start window {window} ms, release after {timeout} ms. Saved to {path}. Press Enter.",
        "初始延迟 {delay} ms，重复间隔 {interval} ms。点动超时：启动窗口 {window} ms，松开判定 {timeout} ms。已保存到 {path}。按 Enter。",
    ),
    "cal.failed": ("Too few repeats seen ({n}); hold the key longer. Press Enter to try again, Esc to cancel.", "重复次数太少（{n}）；请按住更久。按 Enter 重试，Esc 取消。"),
    "cal.save_failed": ("Could not save the config: {error}", "无法保存配置：{error}"),
    # generic
    "yes": ("yes", "是"),
    "no": ("no", "否"),
    "err.config": ("Config problem: {error}", "配置问题：{error}"),
    "err.simulator": ("pendant: the embedded simulator did not start ({error}). Use --host to connect to a controller.", "pendant：内置仿真器未能启动（{error}）。请用 --host 连接控制器。"),
    "err.request": ("The controller did not answer: {error}", "控制器无应答：{error}"),
    # parameter form (pendant_tui/widgets/form.py)
    "form.apply": ("Apply", "应用"),
    "form.revert": ("Drop edits", "撤销修改"),
    "form.apply_row": ("[ Apply ] {n} change(s): ctrl+s or enter here", "[ 应用 ] {n} 处修改：ctrl+s 或在此按回车"),
    "form.applying": ("Applying... (sent, reading back)", "应用中...（已发送，正在回读）"),
    "form.invalid": ("Not applied: {n} field(s) to correct", "未应用：{n} 个字段需更正"),
    "form.was": ("was {value}", "原 {value}"),
    "form.not_taken": ("not taken: controller keeps {value}", "未被接受：控制器保持 {value}"),
    "form.on": ("ON", "开"),
    "form.off": ("OFF", "关"),
    "form.err.bool": ("must be ON or OFF (1 or 0)", "须为开或关（1 或 0）"),
    "form.err.int": ("must be a whole number", "须为整数"),
    "form.err.float": ("must be a number", "须为数字"),
    "form.err.finite": ("must be a finite number", "须为有限数"),
    "form.err.floats": ("'{item}' is not a number (numbers separated by spaces)", "'{item}' 不是数字（以空格分隔的数字）"),
    "form.err.readonly": ("cannot be edited here", "此处不可编辑"),
    # confirmations (pendant_tui/widgets/confirm.py)
    "confirm.keys": ("y = yes, any other key = no, space = STOP", "y = 是，其他任意键 = 否，空格 = 停止"),
    "confirm.held": ("A key is still held: release it, then press y or another key.", "仍有按键被按住：请松开，再按 y 或其他键。"),
    # big tables (pendant_tui/widgets/table.py)
    "table.filter": ("Filter", "筛选"),
    "table.filter.hint": ("filter: type words; enter keeps it, escape clears it", "筛选：输入关键词；回车保留，Esc 清除"),
    "table.filtered": ("{shown} of {total} rows match '{query}' (escape clears)", "{total} 行中 {shown} 行匹配 '{query}'（Esc 清除）"),
    "table.count": ("{n} rows; / filters", "共 {n} 行；/ 筛选"),
}

#: binding id -> i18n id of its long (command palette) description, where that is not the footer's
#: ``<id>.short`` without ``.short``. Here, not in the app, so a page adds its own without importing
#: the app (the app imports the pages).
ACTION_DESCRIPTIONS: dict[str, str] = {
    "stop": "act.stop",
    "stop.always": "act.stop_always",
    "quit": "act.quit",
    "retry": "act.retry",
    "language": "act.language",
}


def set_language(lang: str | None) -> str:
    global _LANG
    _LANG = "zh" if (lang or "").lower().startswith(("zh", "cn", "chinese")) else "en"
    return _LANG


def language() -> str:
    return _LANG


def t(key: str, /, **kw) -> str:
    return t_in(_LANG, key, **kw)


def t_in(lang: str, key: str, /, **kw) -> str:
    """``t`` in the given language, whatever the current one (the palette finds both)."""
    pair = STRINGS.get(key)
    text = key if pair is None else (pair[1] if lang == "zh" and pair[1] else pair[0])
    if kw:
        try:
            return text.format(**kw)
        except (KeyError, IndexError, ValueError):
            return text
    return text


def stale_mark(value: str, stale: bool) -> str:
    """A value as shown while the values are stale: one "?" after it, none after an unknown "?"."""
    return value + "?" if stale and not value.endswith(t("sb.unknown")) else value


def value_name(kind: str, value) -> str:
    """A state value in words (``value_name("servo", 3)`` -> "Running"); unknown values stay visible."""
    if value is None:
        return t("sb.unknown")
    key = f"{kind}.{value}"
    if key in STRINGS:
        return t(key)
    return f"{kind} {value}"
