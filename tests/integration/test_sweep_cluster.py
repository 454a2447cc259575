"""Sweeps on a real two-node Ray cluster that shares no file with the driver (issue 21).

One cluster for the module (``loopback_cluster.py``): a plain ``ray start --head`` with token
authentication on, a second node joined with ``ray start --address``, both on 127.0.0.1, each with
its own HOME and temp dirs, neither able to see the driver's folder. The driver is armstone's CLI
with the head's HOME (the user on the head machine) and no Ray variable set.
"""

from __future__ import annotations

import json
import re
import shutil
import tempfile
from pathlib import Path

import pytest
from helpers import cli, make_project
from loopback_cluster import LoopbackCluster

ROOT = Path(__file__).resolve().parents[2]
SMOKE = str(ROOT / "pipelines" / "smoke.yaml")
# Small inputs, real stages: one layer of a 0.4 m outline (its corner kept), the map without its
# IK agreement check. The two points differ in the MPC's mode, so they share everything up to regions.
SMALL = ["--set", "simulate.layers=[0]", "--set", "task.source.outline.points_m=[[0.0, -0.2], [0.3, -0.2], [0.3, -0.1]]",
         "--set", "irm.agreement.n_points=0"]
POINTS = ["--axis", "simulate.mpc.mode=hybrid,quadratic"]
MADE_LOCALLY = ("task", "robot", "irm")  # the cluster run starts from these (the map is the slow part)


@pytest.fixture(scope="module")
def cluster():
    root = Path(tempfile.mkdtemp(prefix="ar"))  # short: Ray's socket paths live under it
    (root / "driver").mkdir()
    try:
        with LoopbackCluster(root, hidden=root / "driver") as c:
            yield c
    finally:
        shutil.rmtree(root, ignore_errors=True)


def _driver(cluster: LoopbackCluster, home: Path | None = None, **extra: str) -> dict[str, str | None]:
    env: dict[str, str | None] = {**cluster.env_of("head"), **extra}
    if home is not None:
        env["HOME"] = str(home)
    return env


def _demo(cluster: LoopbackCluster, name: str) -> Path:
    return make_project(cluster.hidden / name)


def test_the_cluster_listens_on_loopback_only(cluster: LoopbackCluster) -> None:
    listening = cluster.listeners()
    assert listening, "no listening socket found for the cluster's processes"
    assert {ip for ip, _, _ in listening} <= {"127.0.0.1", "::ffff:127.0.0.1"}, listening


def test_a_failure_to_authenticate_is_one_clear_message(cluster: LoopbackCluster, tmp_path: Path) -> None:
    proj = _demo(cluster, "auth")
    args = ["sweep", "demo", "--axis", "total.scale=1,2", "--address", cluster.address]
    no_token = tmp_path / "no-token"
    no_token.mkdir()
    r = cli(args, proj, extra_env=_driver(cluster, home=no_token))
    assert r.returncode == 2, r.stdout + r.stderr
    assert "uses Ray token authentication and this machine has no token" in r.stderr
    assert "ray get-auth-token" in r.stderr and "Traceback" not in r.stdout + r.stderr
    wrong = tmp_path / "wrong-token"
    (wrong / ".ray").mkdir(parents=True)
    (wrong / ".ray" / "auth_token").write_text("not-the-head-s-token\n")
    r = cli(args, proj, extra_env=_driver(cluster, home=wrong))
    assert r.returncode == 2 and "rejected the token" in r.stderr and "Traceback" not in r.stderr, r.stderr
    r = cli(args, proj, extra_env=_driver(cluster, RAY_AUTH_MODE="disabled"))
    assert r.returncode == 2 and "RAY_AUTH_MODE=disabled here; unset" in r.stderr, r.stderr
    r = cli(["sweep", "demo", "--axis", "total.scale=1,2", "--address", "127.0.0.1:1"], proj,
            extra_env=_driver(cluster))
    assert r.returncode == 2 and "nothing listens on port 1" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not (proj / "runs").exists() and not (proj / ".armstone").exists()  # nothing written


def test_shared_mode_on_nodes_that_do_not_see_the_store_says_so(cluster: LoopbackCluster) -> None:
    proj = _demo(cluster, "shared")
    r = cli(["sweep", "demo", "--axis", "total.scale=1,2", "--address", cluster.address, "--store-mode", "shared"],
            proj, timeout=300, extra_env=_driver(cluster))
    assert r.returncode == 1, r.stdout + r.stderr
    assert "store mode shared (as asked)" in r.stdout
    assert "does not see the store" in r.stdout + r.stderr and "--store-mode ship" in r.stdout + r.stderr
    assert "Traceback" not in r.stdout + r.stderr


def test_a_stage_failing_on_a_node_is_reported_in_ship_mode(cluster: LoopbackCluster) -> None:
    proj = _demo(cluster, "fail")
    r = cli(["sweep", "demo", "--axis", "total.fail=false,true", "--address", cluster.address], proj, timeout=300,
            extra_env=_driver(cluster))
    assert r.returncode == 1, r.stdout + r.stderr
    assert "store mode ship (head, worker cannot see" in r.stdout
    assert "demo failure requested" in r.stdout + r.stderr and "Traceback" not in r.stdout + r.stderr
    points = [json.loads(p.read_text()) for p in sorted(proj.glob("runs/sweeps/*/points/*.json"))]
    assert sorted(p["state"] for p in points) == ["done", "failed"]


def _points(proj: Path) -> dict[str, dict]:
    (folder,) = list((proj / "runs" / "sweeps").iterdir())
    return {json.dumps(p["values"], sort_keys=True): p
            for p in (json.loads(f.read_text()) for f in sorted((folder / "points").glob("*.json")))}


@pytest.mark.slow
def test_two_node_sweep_with_no_shared_files_equals_the_local_executor(cluster: LoopbackCluster, tmp_path: Path) -> None:
    """The issue's test: a two-point smoke sweep in ship mode (auto finds no node sees the store)."""
    local = tmp_path / "local"
    local.mkdir()
    r = cli(["sweep", SMOKE, *POINTS, *SMALL], local, timeout=900)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    want = _points(local)
    drv = cluster.hidden / "smoke"
    keys = next(iter(want.values()))["keys"]
    for st in MADE_LOCALLY:  # the driver's store starts with the task, the robot and the map
        shutil.copytree(local / ".armstone" / "artifacts" / keys[st], drv / ".armstone" / "artifacts" / keys[st])

    r = cli(["sweep", SMOKE, *POINTS, *SMALL, "--address", cluster.address, "--workers", "2"], drv, timeout=900,
            extra_env=_driver(cluster))
    out = r.stdout + r.stderr
    assert r.returncode == 0, out[-4000:]
    assert "3 already in the store" in out, out
    assert re.search(r"2 Ray node\(s\), store mode ship \((head, worker|worker, head) cannot see", out), out
    ran = [line.split() for line in r.stdout.splitlines() if " done on " in line]
    assert len(ran) == 9 and {line[4] for line in ran} == {"head", "worker"}, ran  # both nodes ran stages

    got = _points(drv)
    assert got.keys() == want.keys() and len(got) == 2
    untimed = lambda m: {n: v for n, v in m.items() if "time" not in n and not n.endswith("_s")}  # noqa: E731
    for point, w in want.items():
        g = got[point]
        assert g["state"] == "done" and g["keys"] == w["keys"]
        for st in ("plan", "smooth", "regions", "simulate", "evaluate", "report"):
            assert untimed(g["metrics"][st]) == untimed(w["metrics"][st]), (point, st)
        nodes = dict(g["nodes"])
        assert set(nodes.values()) <= {"head", "worker", "store"} and {nodes[st] for st in MADE_LOCALLY} == {"store"}
    runs = [json.loads(f.read_text()) for f in (drv / "runs" / "sweeps").glob("*/stage_runs/*.json")]
    assert len(runs) == 9 and all(rec["ship"]["out_bytes"] > 0 for rec in runs)
    assert any(rec["ship"]["in_bytes"] > 0 for rec in runs)

    st = cli(["sweep", "status", SMOKE, *POINTS, *SMALL], drv, extra_env=_driver(cluster))
    assert st.returncode == 0 and "2 done, 0 failed, 0 pending" in st.stdout, st.stdout + st.stderr
    assert "ran on: task store, robot store, irm store, plan " in st.stdout
    assert " head" in st.stdout and " worker" in st.stdout

    # each node worked in its own temporary directory, and no file there names the driver's store
    store = str(drv / ".armstone")
    for node in ("head", "worker"):
        cache = next(cluster.tmp(node).glob("armstone-ship-*"))
        assert any((cache / "artifacts").iterdir())
        for f in cluster.nodes[node].rglob("*"):
            if f.is_file() and f.stat().st_size < 50_000_000:
                assert store.encode() not in f.read_bytes(), f
