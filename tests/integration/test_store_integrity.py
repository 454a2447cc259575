"""Bit rot never passes: flipped bytes with the size and mtime put back are found by status, show,
verify and the run, and an input damaged while a stage runs is found when the stage reads it."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from helpers import make_project


def _rot(path: Path, n: int = 4) -> None:
    """Flip ``n`` bytes in place and restore the mtime, as a failing disk would (`touch -r`)."""
    st = path.stat()
    data = bytearray(path.read_bytes())
    for i in range(n):
        data[(7 + 13 * i) % len(data)] ^= 0x20
    path.write_bytes(bytes(data))
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns))
    assert path.stat().st_size == st.st_size and path.stat().st_mtime_ns == st.st_mtime_ns


def _key_of(proj: Path, inproc, stage: str) -> str:
    code, out, _ = inproc(["pipeline", "status", "demo", "--json"], proj)
    return next(d["key"] for d in json.loads(out) if d["stage"] == stage)


def test_rot_with_the_mtime_restored_is_damaged_everywhere_and_recomputed(tmp_path: Path, inproc) -> None:
    proj = make_project(tmp_path)
    assert inproc(["pipeline", "run", "demo"], proj)[0] == 0
    key = _key_of(proj, inproc, "source")
    art = proj / ".armstone" / "artifacts" / key
    good = (art / "summary.json").read_bytes()
    inproc(["pipeline", "status", "demo"], proj)  # a first look at the store may leave trust behind
    _rot(art / "summary.json")
    _rot(art / "u1" / "x.npz")

    code, out, _ = inproc(["pipeline", "status", "demo", "--json"], proj)
    status = {d["stage"]: d for d in json.loads(out)}
    assert code == 1
    assert status["source"]["status"] == "damaged" and "fails its" in status["source"]["reason"]
    assert status["total"]["status"] == "cached"

    code, out, err = inproc(["artifacts", "show", key[:10]], proj)
    assert code == 1 and "is damaged" in err and "summary.json" in err

    code, out, _ = inproc(["artifacts", "verify", key[:10]], proj)
    assert code == 1
    assert "summary.json fails its xxh3_128 checksum" in out and "u1/x.npz fails its xxh3_128 checksum" in out
    code, out, _ = inproc(["artifacts", "verify", "--all", "--json"], proj)
    report = {a["key"]: a["damaged"] for a in json.loads(out)["artifacts"]}
    assert code == 1 and len(report[key]) == 2 and sum(map(len, report.values())) == 2

    code, out, _ = inproc(["pipeline", "run", "demo"], proj)
    assert code == 0
    assert "run     source" in out and "its artifact is damaged (" in out
    assert (art / "summary.json").read_bytes() == good
    assert inproc(["artifacts", "verify", "--all"], proj)[0] == 0
    assert inproc(["pipeline", "status", "demo"], proj)[0] == 0


def test_an_unlisted_file_in_an_artifact_is_damage(tmp_path: Path, inproc) -> None:
    proj = make_project(tmp_path)
    inproc(["pipeline", "run", "demo"], proj)
    key = _key_of(proj, inproc, "total")
    (proj / ".armstone" / "artifacts" / key / "extra.json").write_text("{}")
    code, out, _ = inproc(["artifacts", "verify", key], proj)
    assert code == 1 and "extra.json is not in the manifest" in out


def test_verify_needs_keys_or_all(tmp_path: Path, inproc) -> None:
    proj = make_project(tmp_path)
    code, _, err = inproc(["artifacts", "verify"], proj)
    assert code == 2 and "--all" in err


def test_an_input_that_rots_while_the_run_is_under_way_is_found_when_read(tmp_path: Path, inproc,
                                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    """The cache check passes, then the input's bytes change before the next stage reads them:
    the stage's read finds it, the input is recomputed, the stage runs again on good bytes."""
    from armstone.pipeline.runner import Runner

    proj = make_project(tmp_path)
    assert inproc(["pipeline", "run", "demo", "--until", "source"], proj)[0] == 0
    key = _key_of(proj, inproc, "source")
    victim = proj / ".armstone" / "artifacts" / key / "summary.json"
    good = victim.read_bytes()
    decide = Runner.decide

    def decide_then_rot(self, *args, **kwargs):
        out = decide(self, *args, **kwargs)
        if victim.read_bytes() == good:
            _rot(victim)
        return out

    monkeypatch.setattr(Runner, "decide", decide_then_rot)
    code, out, err = inproc(["pipeline", "run", "demo"], proj)
    assert code == 0, err
    assert "cached  source" in out
    assert "total: its input source is damaged (summary.json fails its xxh3_128 checksum); recomputing source" in out
    assert victim.read_bytes() == good
    run = sorted((proj / "runs" / "demo").iterdir())[-1]
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["total"]["total"] == pytest.approx(2 * json.loads(good)["sum"])


def test_with_only_a_damaged_input_is_an_error_that_says_what_to_run(tmp_path: Path, inproc,
                                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    from armstone.pipeline.artifact import Artifact

    proj = make_project(tmp_path)
    assert inproc(["pipeline", "run", "demo", "--until", "source"], proj)[0] == 0
    key = _key_of(proj, inproc, "source")
    victim = proj / ".armstone" / "artifacts" / key / "summary.json"
    path = Artifact.path

    def rot_then_read(self, name):
        if name == "summary.json" and self.key == key:
            _rot(victim)
        return path(self, name)

    monkeypatch.setattr(Artifact, "path", rot_then_read)
    code, _, err = inproc(["pipeline", "run", "demo", "--only", "total"], proj)
    assert code == 2
    assert "summary.json fails its xxh3_128 checksum (an input of stage 'total')" in err
    assert "run without --only/--until to recompute stage 'source'" in err and "Traceback" not in err
    assert not (proj / ".armstone" / "artifacts" / key).exists(), "the damaged artifact stayed in the store"
