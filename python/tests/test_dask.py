"""cellarray.dask on a LocalCluster of two worker processes: results equal the serial ones
exactly (rows, order, numbers), models travel self-contained and compile once per worker,
a worker killed mid-sweep costs a retry, and failures on a worker are clear exceptions."""

import os
import re
import shutil
import signal
import threading
import time
from pathlib import Path
from typing import Any, Callable, Dict, Iterator, List, Sequence, Tuple

import numpy as np
import numpy.typing as npt
import pytest
from distributed import Client, LocalCluster

import cellarray as ca
import cellarray.dask as cd


@pytest.fixture(scope="module")
def client() -> Iterator[Client]:
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def serial_grid(model: ca.Model, runs: Sequence[Dict[str, float]], **sim: Any) -> List[Tuple[float, ...]]:
    rows: List[Tuple[float, ...]] = []
    for p in runs:
        r = model.simulate(params=p, **sim)
        rows.append(tuple(p.values()) + tuple(float(c[-1]) for c in r.outputs.values()))
    return rows


def test_a_parameter_grid_equals_the_serial_runs(client: Client) -> None:
    m = ca.load("examples/tunable.cell", "Tuned")
    grid = {"k": [40.0, 50.0, 60.0], "m": [0.02, 0.03]}
    sim: Dict[str, Any] = dict(t_end=0.2, dt=1e-4, all_inputs="ramp(0, 0.1, 1)")
    table = cd.grid(client, m, grid, **sim)
    runs = [{"k": k, "m": mm} for k in grid["k"] for mm in grid["m"]]
    assert table.dtype.names == ("k", "m", *m.output_names)
    assert [tuple(r) for r in table] == serial_grid(m, runs, **sim)
    # a list of runs, and a summary of one's own
    table = cd.grid(client, m, [{"k": 55.0}, {"k": 45.0}], summary=lambda r: {"peak": float(np.abs(r.y).max())}, **sim)
    assert table.dtype.names == ("k", "peak")
    assert table["peak"][1] == float(np.abs(m.simulate(params={"k": 45.0}, **sim).y).max())


def test_models_travel_with_their_imports_and_data_files(client: Client, tmp_path: Path) -> None:
    lib = tmp_path / "lib"
    lib.mkdir()
    (lib / "cells.cell").write_text("cell Soft { param k = 1.0; param c = 0.5; input theta; force = k*(xR - xL) + c*(vR - vL) + theta; }\n")
    text = 'import "lib/cells.cell";\narray Pair { tunable param k = 40.0; cell = Soft(k = k); mass = 0.01; fingerprint = [# | 3 | 1 ; 2 | 1 | #]; group all = [1..3]; }\n'
    profile = tmp_path / "profile.csv"
    profile.write_text("t,v\n0,0\n0.05,1\n0.1,0.2\n")
    m = ca.loads(text, "Pair", name="pair.cell", dir=str(tmp_path))
    sim: Dict[str, Any] = dict(t_end=0.15, dt=1e-4, all_inputs=f"table({profile})")
    runs = [{"k": k} for k in (30.0, 40.0, 50.0)]
    want = serial_grid(m, runs, **sim)
    bundle = cd.Bundle.of(m, [sim["all_inputs"]])
    assert sorted(p for p, _ in bundle.files) == ["__main__.cell", os.path.join("lib", "cells.cell")]
    assert len(bundle.data) == 1
    shutil.rmtree(tmp_path)  # nothing on disk: the workers get everything from the bundle
    table = cd.grid(client, bundle, runs, **sim)
    assert [tuple(r) for r in table] == want
    # compiled once per worker process, however many runs it took
    key = bundle.key()
    counts = client.run(cd.compiles)
    assert all(c.get(key, 0) <= 1 for c in counts.values()), counts
    assert sum(c.get(key, 0) for c in counts.values()) >= 1


def test_every_topology_equals_the_serial_table(client: Client) -> None:
    serial = ca.topology_table(7)
    parallel = cd.topology_table(client, 7, tasks=5)
    serial_meta, parallel_meta = serial.dtype.metadata, parallel.dtype.metadata
    assert serial_meta is not None and parallel_meta is not None
    assert len(parallel) == len(serial) == ca.count_topologies(7) - serial_meta["failed"]
    assert (parallel == serial).all()
    assert parallel_meta["failed"] == serial_meta["failed"]
    # with the distance to an array, from the tasks
    near = "[# | 3 | 1 ; 2 | 1 | #]"
    assert (cd.topology_table(client, 6, tasks=3, near=near) == ca.topology_table(6, near=near)).all()


def test_monte_carlo_runs_feed_one_estimate(client: Client) -> None:
    m = ca.load("examples/mc_load.cell", "Rod")
    runs = [{"all_inputs": f"broadcast(0.5, 20, {seed})"} for seed in range(1, 5)]
    kw: Dict[str, Any] = dict(world=["x", "v"], action=["act.g1", "act.g2"], t_end=4.0, dt=1e-3, every=10)
    got = cd.mc_runs(client, m, runs, **kw, bins=4)
    series: List[Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]] = []
    for r in runs:
        res = m.simulate(4.0, dt=1e-3, every=10, all_inputs=r["all_inputs"], record_states=True, record_inputs=True)
        series.append((np.column_stack([res["x"], res["v"]]), np.column_stack([res["act.g1"], res["act.g2"]])))
    want = ca.mc(series, bins=4)
    for k in ("mc_w_bits", "mc_a_bits", "samples"):
        assert got[k] == want[k]
    for (gw, ga), (ww, wa) in zip(got["runs"], series):
        np.testing.assert_array_equal(gw, ww)
        np.testing.assert_array_equal(ga, wa)


def test_a_worker_killed_mid_sweep_costs_a_retry_not_a_row(client: Client) -> None:
    m = ca.load("examples/tunable.cell", "Tuned")
    sim: Dict[str, Any] = dict(t_end=2.0, dt=2e-5, all_inputs="sine(0.5, 3, 0)")
    runs = [{"k": 40.0 + i} for i in range(10)]
    t0 = time.perf_counter()
    m.simulate(params=runs[0], **sim)
    one = time.perf_counter() - t0
    want = serial_grid(m, runs, **sim)
    pids = client.run(os.getpid)
    out: Dict[str, npt.NDArray[np.void]] = {}
    th = threading.Thread(target=lambda: out.setdefault("table", cd.grid(client, m, runs, **sim)))
    th.start()
    # kill one worker while it is running a task
    deadline = time.time() + 30
    while not any(client.processing().values()) and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(min(1.0, 2 * one))
    assert th.is_alive(), "the sweep ended before a worker could be killed; make the runs longer"
    victim = sorted(pids.values())[0]
    os.kill(victim, signal.SIGKILL)
    th.join(timeout=300)
    assert not th.is_alive()
    assert [tuple(r) for r in out["table"]] == want
    assert victim not in client.run(os.getpid).values()


def test_a_model_that_fails_to_compile_on_a_worker_is_a_clear_exception(client: Client) -> None:
    broken = cd.Bundle(files=(("m.cell", "cell X {\n  force = ;\n}\n"),), main="m.cell", model="X")
    with pytest.raises(ca.CompileError) as e:
        client.submit(lambda b: b.open(), broken, pure=False).result()
    assert "m.cell:2:" in str(e.value) and "^" in str(e.value)
    # the cluster goes on
    assert client.submit(lambda: 1 + 1).result() == 2
    m = ca.load("examples/tunable.cell", "Tuned")
    with pytest.raises(ValueError, match="no tunable param `nope`"):
        cd.grid(client, m, {"nope": [1.0]}, t_end=0.1, dt=1e-3)


def _final_outputs(model: ca.Model) -> Tuple[float, ...]:
    return tuple(float(v) for v in model.simulate(0.1, dt=1e-4, all_inputs="step(0.02, 1)").y[-1])


def test_a_plain_model_goes_to_a_dask_task(client: Client) -> None:
    """A Model pickles as its source: submitted as an argument, it compiles on the worker."""
    m = ca.load("examples/tunable.cell", "Tuned")
    assert client.submit(_final_outputs, m, pure=False).result() == _final_outputs(m)
    back = client.submit(lambda mm: mm, m, pure=False).result()
    assert back == m


@pytest.mark.parametrize(
    "call, text",
    [
        (lambda c, m: cd.grid(c, m, {"k": [1.0]}, t_end=0.1, dt=0), "dt must be a positive step"),
        (lambda c, m: cd.grid(c, m, {"k": [1.0]}, t_end=0.1, dt=1e-3, every=10**6), "every must be at most"),
        (lambda c, m: cd.grid(c, m, {"k": [1.0]}, t_end=0.1, method="euler", dt=1e-3), "method must be one of"),
        (lambda c, m: cd.mc_runs(c, m, [{}], world=["x"], action=["x"], t_end=0.1, dt=1e-3, lag=0), "lag must be"),
        (lambda c, m: cd.mc_runs(c, m, [{"input": {}}], world=["x"], action=["x"], t_end=0.1, dt=1e-3), "unknown key `input`"),
        (lambda c, m: cd.topology_table(c, 4, tasks=0), "tasks must be a whole number"),
        (lambda c, m: cd.topology_table(c, 0), "n (the number of cells) must be 1 to"),
        (lambda c, m: cd.topology_table(c, 17, near="[# | 1 ; 1 | #]"), "at most 16 cells"),
        (lambda c, m: cd.topology_table(c, 4, near="[# | 9 ; 1 | #]"), "malformed fingerprint"),
    ],
)
def test_dask_helpers_check_their_arguments_on_the_client(client: Client, call: Callable[[Any, ca.Model], Any], text: str) -> None:
    class NoSubmit:
        """The client, but submitting anything fails the test."""

        def __getattr__(self, name: str) -> Any:
            if name in ("submit", "map", "compute"):
                raise AssertionError(f"client.{name} was called before the arguments were checked")
            return getattr(client, name)

    m = ca.load("examples/tunable.cell", "Tuned")
    with pytest.raises(ValueError, match=re.escape(text)):
        call(NoSubmit(), m)
