"""Helpers for the program editor's tests: an app on a simulator whose state dir holds given jobs."""

from __future__ import annotations

import dataclasses

from pendant_helpers import make_app, screen_text, until_live, wait_for


def job_file(name: str, lines: list[str], points: dict[str, str] | None = None, robot: int = 1) -> str:
    """A job file as docs/job-format.md describes it."""
    out = ["; test job", f"JOB {name}", f"ROBOT {robot}", "/INST", "NOP", *lines, "END", "/POS"]
    out += [f"{k} = {v}" for k, v in (points or {}).items()]
    out.append("/VAR")
    return "\n".join(out) + "\n"


def editor_app(tmp_path, jobs: dict[str, str] | None = None, **kw):
    """make_app on a simulator with its state in tmp_path/sim, holding ``jobs`` (file name -> text)."""
    state = tmp_path / "sim"
    (state / "job" / "R1").mkdir(parents=True, exist_ok=True)
    for name, text in (jobs or {}).items():
        (state / "job" / "R1" / name).write_text(text, encoding="utf-8")
    app = make_app(tmp_path, start_page=kw.pop("start_page", "jog"), **kw)
    app.sim_config = dataclasses.replace(app.sim_config, state_dir=str(state))
    app.sim_state = state
    return app


async def open_editor(pilot, app, job: str):
    """Show the editor and open ``job`` the way the Programs page does."""
    await until_live(pilot, app)
    app.store.editor.state.ed_job = "-"  # the page must not ask for a name: the test opens one
    await app.switch_mode("editor")
    await pilot.pause(0.05)
    page = app.screen
    assert await page.open(job)
    await wait_for(pilot, lambda: not app.store.editor.state.ed_loading, what="job read")
    await pilot.pause(0.1)
    return page


async def settled(pilot, app, timeout: float = 5.0):
    """Wait until the editor has no edit in flight."""
    await pilot.pause(0.05)
    await wait_for(pilot, lambda: not app.store.editor.state.ed_busy and not app.workers._workers, timeout, what="edit settled")
    await pilot.pause(0.1)


def listing(app) -> list[str]:
    return [i.to_listing() for i in app.store.editor.state.ed_lines]


__all__ = ["editor_app", "job_file", "listing", "open_editor", "screen_text", "settled"]
