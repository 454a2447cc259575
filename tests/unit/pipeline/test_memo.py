"""The memo of units shared across a stage's artifacts (armstone/pipeline/memo.py), through the real
store and runner: an entry made by one artifact is handed out done to another, a damaged one is
recomputed with a warning, gc keeps what a kept artifact lists and nothing else, and touches
nothing while a stage holds the memo."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
from pydantic import Field

from armstone.pipeline.executor import LocalExecutor
from armstone.pipeline.keys import key_material, stage_key
from armstone.pipeline.progress import Reporter
from armstone.pipeline.runner import Decision, Runner
from armstone.pipeline.spec import Pipeline, ResolvedStage
from armstone.pipeline.stage import StageConfig, StageContext, StageDef
from armstone.pipeline.store import Store
from armstone.pipeline.store_gc import collect
from armstone.pipeline.yamlsrc import Loc

COMPUTED: list[int] = []  # the items the stage computed (not found in the memo), in this process


class SquaresConfig(StageConfig):
    items: list[int] = Field(default_factory=list)
    tag: str = ""  # in the artifact key, not in the items' memo keys


def _item_key(x: int) -> str:
    return hashlib.sha256(f"square:{x}".encode()).hexdigest()


def squares_run(ctx: StageContext[SquaresConfig]) -> dict[str, float]:
    total = 0
    for i, x in enumerate(ctx.config.items):
        entry = ctx.memo.get(_item_key(x), label=f"item{i}")
        if not entry.done:
            COMPUTED.append(x)
            entry.save_text("square.txt", str(x * x))
            entry.commit()
        total += int(entry.read_text("square.txt"))
    ctx.out.save_text("total.txt", str(total))
    return {"total": float(total)}


STAGE = StageDef(name="squares", version="1", config=SquaresConfig, run=squares_run)


def _run(store: Store, tmp_path: Path, force: bool = False, **config):
    model = SquaresConfig.model_validate(config)
    cj = model.model_dump(mode="json")
    material = key_material("squares", "1", cj, {}, {})
    key = stage_key(material)
    rs = ResolvedStage("squares", "squares", STAGE, model, cj, {}, {}, Loc("<test>"))
    p = Pipeline("test", tmp_path, tmp_path, "", {"squares": rs})
    executor = LocalExecutor(1)
    try:
        d = (Decision("squares", "squares", key, "cached", "forced", "run") if force else
             Decision("squares", "squares", key, "missing", "new", "cached" if store.has(key) else "run"))
        return Runner(store, Reporter(quiet=True, plain=True), executor).run_decided(p, rs, d, material, {})
    finally:
        executor.close()


@pytest.fixture()
def store(tmp_path):
    warnings: list[str] = []
    s = Store(tmp_path / "store", warn=warnings.append)
    s.warnings = warnings  # type: ignore[attr-defined]
    COMPUTED.clear()
    return s


def _reused(art) -> dict[str, bool]:
    return {u["unit"]: u["reused"] for u in art.manifest["memo"]}


def test_an_entry_made_by_one_artifact_is_reused_by_another(store, tmp_path):
    a = _run(store, tmp_path, items=[2, 3], tag="a")
    b = _run(store, tmp_path, items=[3, 4], tag="b")
    assert a.key != b.key and COMPUTED == [2, 3, 4]
    assert _reused(a) == {"item0": False, "item1": False} and _reused(b) == {"item0": True, "item1": False}
    assert a.read_text("total.txt") == "13" and b.read_text("total.txt") == "25"
    assert sorted(p.name for p in (store.root / "memo" / "squares").iterdir()) == sorted(map(_item_key, [2, 3, 4]))


def test_a_damaged_entry_is_recomputed_with_a_warning(store, tmp_path):
    _run(store, tmp_path, items=[5], tag="a")
    (store.root / "memo" / "squares" / _item_key(5) / "square.txt").write_text("26")
    assert store.check_memo() and "is damaged" not in " ".join(store.warnings)
    b = _run(store, tmp_path, items=[5], tag="b")
    assert COMPUTED == [5, 5] and _reused(b) == {"item0": False} and b.read_text("total.txt") == "25"
    assert any("memo entry item0" in w and "damaged" in w and "recomputing" in w for w in store.warnings)
    assert store.check_memo() == []


def test_gc_keeps_the_entries_a_kept_artifact_lists_and_nothing_else(store, tmp_path):
    a = _run(store, tmp_path, items=[2, 3], tag="a")
    b = _run(store, tmp_path, items=[3, 4], tag="b")
    memo = store.root / "memo" / "squares"
    dry = collect(store, {b.key}, dry_run=True)
    assert f"memo/squares/{_item_key(2)}" in {i.path for i in dry if i.removed} and (memo / _item_key(2)).is_dir()
    items = collect(store, {b.key})
    assert {i.path for i in items if i.removed} >= {f"artifacts/{a.key}", f"memo/squares/{_item_key(2)}"}
    assert sorted(p.name for p in memo.iterdir()) == sorted(map(_item_key, [3, 4]))
    collect(store, set())
    assert list(memo.iterdir()) == []


def test_gc_touches_no_entry_while_a_stage_holds_the_memo(store, tmp_path):
    _run(store, tmp_path, items=[2], tag="a")
    running = store.memo("squares")
    running.get(_item_key(9), label="item0")  # a stage running now: holds the memo
    try:
        items = collect(store, set())
        memo_items = [i for i in items if i.path.startswith("memo/")]
        assert memo_items and all(not i.removed and "running stage" in i.why for i in memo_items)
        assert (store.root / "memo" / "squares" / _item_key(2)).is_dir()
    finally:
        running.abandon()
        running.close()
    assert any(i.removed for i in collect(store, set()) if i.path.startswith("memo/"))


def test_two_writers_of_one_key_keep_one_entry(store):
    m1, m2 = store.memo("squares"), store.memo("squares")
    try:
        e1, e2 = m1.get(_item_key(7), "x"), m2.get(_item_key(7), "x")
        assert not e1.done and not e2.done and e1.dir != e2.dir
        e1.save_text("square.txt", "49")
        e2.save_text("square.txt", "49")
        e1.commit()
        e2.commit()  # another run committed it first: this one keeps theirs
        assert e2.done and e2.read_text("square.txt") == "49"
        assert [p.name for p in (store.root / "memo" / "squares").iterdir()] == [_item_key(7)]
    finally:
        m1.close()
        m2.close()


def test_a_failed_stage_leaves_no_half_written_entry(store, tmp_path):
    def failing(ctx):
        ctx.memo.get(_item_key(1), "item0").save_text("square.txt", "1")
        raise RuntimeError("boom")

    global STAGE
    saved = STAGE
    STAGE = StageDef(name="squares", version="1", config=SquaresConfig, run=failing)
    try:
        with pytest.raises(Exception, match="boom"):
            _run(store, tmp_path, items=[1])
    finally:
        STAGE = saved
    assert list((store.root / "memo" / "squares").iterdir()) == []


def test_a_forced_run_computes_every_entry_again_and_replaces_it(store, tmp_path):
    _run(store, tmp_path, items=[2, 3], tag="a")
    entry = store.root / "memo" / "squares" / _item_key(2)
    (entry / "extra.txt").write_text("left by the old entry")
    (entry / "unit.json").write_text((entry / "unit.json").read_text())  # still intact otherwise
    b = _run(store, tmp_path, force=True, items=[2, 3], tag="a")
    assert COMPUTED == [2, 3, 2, 3] and _reused(b) == {"item0": False, "item1": False}
    assert not (entry / "extra.txt").exists() and store.check_memo() == []
    assert [p.name for p in entry.parent.iterdir() if p.name.startswith(".")] == []


def test_artifacts_ls_and_verify_show_the_memo(store, tmp_path, capsys):
    from armstone.cli import main

    _run(store, tmp_path, items=[2, 3], tag="a")
    assert store.memo_sizes()["squares"][0] == 2
    assert main(["artifacts", "ls", "--store", str(store.root)]) == 0
    assert "memo of squares: 2 unit(s)" in capsys.readouterr().out
    (store.root / "memo" / "squares" / _item_key(3) / "square.txt").write_text("10")
    assert main(["artifacts", "verify", "--all", "--store", str(store.root)]) == 1
    assert f"memo/squares/{_item_key(3)}" in capsys.readouterr().out
