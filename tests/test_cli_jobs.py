"""``pendant job ...``, ``pendant pull`` and ``pendant push``, run as real processes against the real
simulator over loopback (its state dir is the test's temp dir, so the disk is checked too)."""

from __future__ import annotations

import hashlib
import json

import pytest

from test_cli import ENV, assert_one_line_error, free_port, pendant  # noqa: F401  (same process helpers)


@pytest.fixture
def sim(tmp_path):
    from pendant_tui.simulator import EmbeddedSimulator, SimConfig

    emb = EmbeddedSimulator(SimConfig(port=0, file_port=0, control_port=0, state_dir=str(tmp_path / "state")))
    emb.start()
    yield emb
    emb.stop()


def addr(sim) -> str:
    return f"127.0.0.1:{sim.sim.port}"


def files(sim) -> list[str]:
    return ["--file-port", str(sim.sim.file_port)]


def job_dir(sim, robot: int = 1):
    return sim.sim.state_dir / "job" / f"R{robot}"


def ok(proc):
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    return proc.stdout


def listing(*lines: str) -> str:
    return "\n".join(["NOP", *lines, "END"]) + "\n"


def test_new_copy_rename_main_delete_on_the_simulators_disk(sim):
    a = addr(sim)
    assert "created Q1.JBR" in ok(pendant("job", "new", a, "Q1", "焊接1"))
    assert (job_dir(sim) / "Q1.JBR").is_file() and (job_dir(sim) / "焊接1.JBR").is_file()
    out = ok(pendant("job", "copy", a, "Q1"))  # no NEW: a name with a numeric suffix is proposed
    assert "Q1.JBR -> Q1_1.JBR" in out and (job_dir(sim) / "Q1_1.JBR").is_file()
    ok(pendant("job", "rename", a, "Q1_1", "Q2"))
    assert not (job_dir(sim) / "Q1_1.JBR").exists() and (job_dir(sim) / "Q2.JBR").is_file()
    assert "main job: Q2" in ok(pendant("job", "main", a, "Q2"))
    assert json.loads((sim.sim.state_dir / "job" / "mainjob.json").read_text())["1"] == "Q2"
    assert "main job: Q2" in ok(pendant("job", "main", a))
    assert "deleted Q2.JBR" in ok(pendant("job", "delete", a, "Q2", "--yes"))
    assert not (job_dir(sim) / "Q2.JBR").exists()
    rows = json.loads(ok(pendant("jobs", a, "--json")))
    assert sorted(r["name"] for r in rows) == ["Q1.JBR", "焊接1.JBR"]
    assert all(r["size"] > 0 and len(r["time"]) == 19 for r in rows)  # the simulator lists size and time


@pytest.mark.parametrize(
    "name, reason",
    [
        ("1Q", "starts with '1'"),
        ("Q", "has 1 characters"),
        ("Q" * 31, "has 31 characters"),
        ("a/b", "no path characters"),
        ("..x", "no path characters"),
        ("Q 1", "contains ' '"),
    ],
)
def test_names_against_the_rule_are_refused_before_connecting(name, reason):
    # nobody listens on the port: a refusal must come before any connection attempt
    proc = pendant("job", "new", f"127.0.0.1:{free_port()}", name)
    assert_one_line_error(proc, "job name refused", reason)
    assert proc.returncode == 2


def test_control_characters_in_a_name_are_refused():
    # argv cannot carry NUL: the rule itself is checked for it, and a control character goes through argv
    from protocol.models.jobs import job_name_problem

    assert "control character" in job_name_problem("a\x00b")
    proc = pendant("job", "new", f"127.0.0.1:{free_port()}", "a\x01b")
    assert_one_line_error(proc, "control character")
    assert proc.returncode == 2


def test_controller_refusals_are_reported_with_its_reason(sim):
    a = addr(sim)
    ok(pendant("job", "new", a, "Q1"))
    taken = pendant("job", "new", a, "Q1")
    assert_one_line_error(taken, "already has a job Q1.JBR")
    assert taken.returncode == 1
    missing = pendant("job", "rename", a, "NOPE", "Q3")
    assert_one_line_error(missing, "no job NOPE.JBR")
    assert missing.returncode == 4
    clash = pendant("job", "copy", a, "Q1", "Q1")
    assert_one_line_error(clash, "already has a job Q1.JBR")
    assert pendant("job", "main", a, "NOPE").returncode == 4
    assert pendant("job", "delete", a, "NOPE", "--yes").returncode == 4


def test_a_refusal_the_controller_pushes_is_exit_1_with_its_text(sim, tmp_path):
    # a job really running on the simulator: it refuses to delete or rename it, with an error message
    from pendant_tui.simulator import runner

    a = addr(sim)
    ok(pendant("job", "new", a, "RUN1"))
    f = tmp_path / "run1.txt"
    f.write_text(listing("TIMER T=30.0"))
    ok(pendant("job", "apply", a, "RUN1", str(f), *files(sim)))

    def run_it():
        s = sim.sim
        s.mode = 2  # run mode, servo ready: 0x2501 as a run-mode start would
        s.robots[1].servo = 1
        runner.start(s, 1, "RUN1")

    sim.call(run_it)
    try:
        assert sim.call(runner.running_job, sim.sim, 1) == "RUN1"
        proc = pendant("job", "delete", a, "RUN1", "--yes")
        assert_one_line_error(proc, "refused JOBFILE_DELETE", "RUN1 is running")
        assert proc.returncode == 1
        proc = pendant("job", "rename", a, "RUN1", "RUN2")
        assert_one_line_error(proc, "refused JOBFILE_RENAME", "is running")
        f.write_text(listing("TIMER T=1.0"))
        proc = pendant("job", "apply", a, "RUN1", str(f), *files(sim))
        assert_one_line_error(proc, "verification failed", "is running")
        assert proc.returncode == 1
    finally:
        sim.call(runner.stop, sim.sim, 1)
    assert (job_dir(sim) / "RUN1.JBR").is_file() and not (job_dir(sim) / "RUN2.JBR").exists()


def test_delete_needs_yes_and_deletes_nothing_without_it(sim):
    a = addr(sim)
    ok(pendant("job", "new", a, "Q1"))
    proc = pendant("job", "delete", a, "Q1")
    assert_one_line_error(proc, "--yes")
    assert proc.returncode == 2
    assert (job_dir(sim) / "Q1.JBR").is_file()
    assert "--yes" in pendant("job", "delete", "--help").stdout


def test_show_and_apply_round_trip_verified(sim, tmp_path):
    a = addr(sim)
    ok(pendant("job", "new", a, "Q1"))
    assert ok(pendant("job", "show", a, "Q1", *files(sim))) == "NOP\nEND\n"
    want = listing("MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10", "TIMER T=0.5", "DOUT OT#(3) ON")
    f = tmp_path / "q1.txt"
    f.write_text(want)
    assert "3 edit(s) (3 insert), verified" in ok(pendant("job", "apply", a, "Q1", str(f), *files(sim)))
    assert ok(pendant("job", "show", a, "Q1", *files(sim))) == want
    f.write_text(listing("MOVJ P0001 VJ=20% PL=0 ACC=10 DEC=10", "DOUT OT#(3) ON", "WAIT IN#(2)=ON T=1.0"))
    dry = ok(pendant("job", "apply", a, "Q1", str(f), "--dry-run", *files(sim)))
    assert "none sent" in dry and ok(pendant("job", "show", a, "Q1", *files(sim))) == want
    assert "(1 insert, 1 modify, 1 delete), verified" in ok(pendant("job", "apply", a, "Q1", str(f), *files(sim)))
    assert ok(pendant("job", "show", a, "Q1", *files(sim))) == f.read_text()
    assert "0 edits" in ok(pendant("job", "apply", a, "Q1", str(f), *files(sim)))


@pytest.mark.parametrize(
    "text, fragments",
    [
        (listing("MOVJ P0001 VJ=10% PL=0", "FOO 3"), ("line 3", "unknown instruction 'FOO'")),
        (listing("TIMER T=abc"), ("line 2", "time: must be a number")),
        ("NOP\nTIMER T=1.0\n", ("line 2", "missing END")),
        (listing("MOVJ P0001 VJ=200% PL=0"), ("line 2", "joint speed must be 1..100 %", "nothing sent")),
    ],
)
def test_apply_refuses_a_bad_listing_with_line_and_reason_and_sends_nothing(sim, tmp_path, text, fragments):
    a = addr(sim)
    ok(pendant("job", "new", a, "Q1"))
    before = (job_dir(sim) / "Q1.JBR").read_bytes()
    f = tmp_path / "bad.txt"
    f.write_text(text)
    proc = pendant("job", "apply", a, "Q1", str(f), *files(sim))
    assert_one_line_error(proc, *fragments)
    assert proc.returncode == 2
    assert (job_dir(sim) / "Q1.JBR").read_bytes() == before


def test_apply_refuses_files_that_are_not_listings(sim, tmp_path):
    a = addr(sim)
    binary = tmp_path / "x.bin"
    binary.write_bytes(b"\xff\xfe\x00NOP")
    proc = pendant("job", "apply", a, "Q1", str(binary), *files(sim))
    assert_one_line_error(proc, "not UTF-8 text")
    assert proc.returncode == 2
    proc = pendant("job", "apply", a, "Q1", str(tmp_path), *files(sim))
    assert_one_line_error(proc, "is a directory")
    assert proc.returncode == 2
    proc = pendant("job", "apply", a, "Q1", str(tmp_path / "absent.txt"), *files(sim))
    assert_one_line_error(proc, "no such file")
    assert proc.returncode == 2
    f = tmp_path / "ok.txt"
    f.write_text(listing())
    missing = pendant("job", "apply", a, "NOPE", str(f), *files(sim))
    assert_one_line_error(missing, "no job NOPE.JBR")
    assert missing.returncode == 4


def test_verification_catches_the_simulators_wrong_edit(sim, tmp_path):
    a = addr(sim)
    ok(pendant("job", "new", a, "Q1"))
    f = tmp_path / "q1.txt"
    f.write_text(listing("TIMER T=0.5", "DOUT OT#(3) ON", "DOUT OT#(4) ON"))
    ok(pendant("job", "apply", a, "Q1", str(f), *files(sim)))
    fault = pendant("sim-fault", f"127.0.0.1:{sim.sim.control_port}", "wrong-edit")
    assert fault.returncode == 0, fault.stderr
    f.write_text(listing("TIMER T=0.5", "DOUT OT#(3) OFF", "DOUT OT#(4) ON"))
    proc = pendant("job", "apply", a, "Q1", str(f), *files(sim))
    assert_one_line_error(proc, "verification failed", "line 3", "expected 'DOUT OT#(3) OFF'")
    assert proc.returncode == 1
    # the fault was one edit: applying again repairs the job, verified
    assert "verified" in ok(pendant("job", "apply", a, "Q1", str(f), *files(sim)))
    assert ok(pendant("job", "show", a, "Q1", *files(sim))) == f.read_text()


def test_pull_and_push_a_robots_jobs_md5_verified(sim, tmp_path):
    a = addr(sim)
    ok(pendant("job", "new", a, "Q1", "Q2"))
    f = tmp_path / "q1.txt"
    f.write_text(listing("TIMER T=0.5"))
    ok(pendant("job", "apply", a, "Q1", str(f), *files(sim)))
    d = tmp_path / "backup"
    out = ok(pendant("pull", a, str(d), *files(sim)))
    assert "2 pulled" in out
    for name in ("Q1.JBR", "Q2.JBR"):
        assert (d / name).read_bytes() == (job_dir(sim) / name).read_bytes()
    assert "0 pulled, 2 already up to date" in ok(pendant("pull", a, str(d), *files(sim)))

    # a local file that differs is not overwritten without --force, and nothing is transferred
    (d / "Q1.JBR").write_text("mine\n")
    proc = pendant("pull", a, str(d), *files(sim))
    assert_one_line_error(proc, "would overwrite 1 local file", "Q1.JBR", "--force")
    assert proc.returncode == 2
    assert (d / "Q1.JBR").read_text() == "mine\n"
    assert "1 pulled" in ok(pendant("pull", a, str(d), "--force", *files(sim)))
    assert (d / "Q1.JBR").read_bytes() == (job_dir(sim) / "Q1.JBR").read_bytes()

    # push: a new job goes up and is checked in the list; a differing one needs --force
    (d / "Q3.JBR").write_bytes((d / "Q1.JBR").read_bytes())
    out = ok(pendant("push", a, str(d), *files(sim)))
    assert "pushed Q3.JBR" in out and "1 pushed, 2 already up to date" in out
    assert (job_dir(sim) / "Q3.JBR").read_bytes() == (d / "Q3.JBR").read_bytes()
    (d / "Q2.JBR").write_text(listing("TIMER T=2.0"))
    proc = pendant("push", a, str(d), *files(sim))
    assert_one_line_error(proc, "would replace 1 job", "Q2.JBR", "--force")
    assert proc.returncode == 2
    assert (job_dir(sim) / "Q2.JBR").read_bytes() != (d / "Q2.JBR").read_bytes()
    ok(pendant("push", a, str(d), "--force", *files(sim)))
    assert (job_dir(sim) / "Q2.JBR").read_bytes() == (d / "Q2.JBR").read_bytes()
    rows = {r["name"]: r for r in json.loads(ok(pendant("jobs", a, "--json")))}
    assert rows["Q2.JBR"]["MD5"] == hashlib.md5((d / "Q2.JBR").read_bytes()).hexdigest()


def test_pull_keeps_a_mismatch_as_partial_and_overwrites_nothing(sim, tmp_path):
    a = addr(sim)
    ok(pendant("job", "new", a, "Q1"))
    d = tmp_path / "backup"
    d.mkdir()
    (d / "Q1.JBR").write_text("old local copy\n")
    # the list's MD5 stops matching the bytes: the file changes behind the list's back
    from pendant_tui.simulator import jobs as sim_jobs

    real = sim_jobs.JobStore.listing
    sim.call(lambda: setattr(sim_jobs.JobStore, "listing", lambda self, r: [dict(e, MD5="0" * 32) for e in real(self, r)]))
    try:
        proc = pendant("pull", a, str(d), "--force", *files(sim))
    finally:
        sim.call(lambda: setattr(sim_jobs.JobStore, "listing", real))
    assert proc.returncode == 1
    assert "kept as Q1.JBR.partial" in proc.stderr
    assert (d / "Q1.JBR").read_text() == "old local copy\n"
    assert (d / "Q1.JBR.partial").read_bytes() == (job_dir(sim) / "Q1.JBR").read_bytes()


def test_push_refuses_bad_files_before_sending_anything(sim, tmp_path):
    a = addr(sim)
    d = tmp_path / "up"
    d.mkdir()
    (d / "GOOD.JBR").write_text(listing())
    (d / "1BAD.JBR").write_text(listing())
    proc = pendant("push", a, str(d), *files(sim))
    assert_one_line_error(proc, "1BAD.JBR", "starts with '1'", "nothing pushed")
    assert proc.returncode == 2
    (d / "1BAD.JBR").unlink()
    (d / "BIN.JBR").write_bytes(b"\xff\xfe\x00")
    proc = pendant("push", a, str(d), *files(sim))
    assert_one_line_error(proc, "BIN.JBR", "not UTF-8 text")
    assert proc.returncode == 2
    assert not (job_dir(sim) / "GOOD.JBR").exists()
    (d / "BIN.JBR").unlink()
    (d / "BIG.JBR").write_bytes(b"x" * (8 * 1024 * 1024 + 1))
    proc = pendant("push", a, str(d), *files(sim))
    assert_one_line_error(proc, "BIG.JBR", "over 8 MiB")
    assert proc.returncode == 2
    (d / "BIG.JBR").unlink()
    empty = tmp_path / "empty"
    empty.mkdir()
    assert_one_line_error(pendant("push", a, str(empty), *files(sim)), "no job files")
    assert pendant("push", a, str(tmp_path / "absent"), *files(sim)).returncode == 2
    other = pendant("push", a, str(d), "--robot", "3", *files(sim))
    assert_one_line_error(other, "--robot 3", "1 robot")
    assert other.returncode == 2


def test_pull_into_a_file_or_an_unwritable_folder_is_refused(sim, tmp_path):
    a = addr(sim)
    f = tmp_path / "afile"
    f.write_text("x")
    proc = pendant("pull", a, str(f), *files(sim))
    assert_one_line_error(proc, "is not a directory")
    assert proc.returncode == 2
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        import os

        if os.access(ro, os.W_OK):
            pytest.skip("running as a user who can write anywhere")
        proc = pendant("pull", a, str(ro), *files(sim))
        assert_one_line_error(proc, "not writable")
        assert proc.returncode == 2
    finally:
        ro.chmod(0o700)


def test_unreachable_controller_is_exit_3():
    proc = pendant("job", "new", f"127.0.0.1:{free_port()}", "Q1", "--timeout", "1")
    assert_one_line_error(proc, "cannot connect")
    assert proc.returncode == 3
    proc = pendant("job", "show", f"127.0.0.1:{free_port()}", "Q1", "--file-port", str(free_port()))
    assert proc.returncode == 3
