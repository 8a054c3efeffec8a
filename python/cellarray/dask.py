"""Studies split into tasks on a ``dask.distributed`` cluster.

- :func:`grid` — runs of one model over a parameter grid or a list of runs, one table row
  per run;
- :func:`topology_table` — every topology of N cells with its static properties, one task
  per contiguous range of the list;
- :func:`mc_runs` — Monte Carlo repetitions (e.g. broadcast inputs with different seeds)
  whose time series feed one morphological-computation estimate.

Models travel self-contained: :class:`Bundle` carries the model's source with every file it
imports and every data file its ``table(…)``/``steps(…)`` signals read, packed on the
client; each worker process writes it to a private folder and compiles it once (cached by
content). Results come back in task order, so they equal the serial results exactly; a
task lost with its worker is run again by Dask on another worker (``allowed-failures``),
which costs time, never a row.

The same code runs on a laptop (``Client(LocalCluster())``), a scheduler address
(``Client("tcp://host:8786")``) or a batch system (``dask_jobqueue.SLURMCluster``).
"""

from __future__ import annotations

import hashlib
import itertools
import os
import re
import tempfile
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Optional, Sequence

import numpy as np

import cellarray

__all__ = ["Bundle", "grid", "topology_table", "mc_runs", "compiles"]

# data files named by signals: table(path[, column]) and steps(path[, column])
_DATA = re.compile(r"\b(table|steps)\(\s*([^,)]+?)\s*(?=[,)])")


@dataclass(frozen=True)
class Bundle:
    """A model and everything it reads, as text: ``files`` maps paths relative to a common
    root to their text, ``main`` is the model's own file among them, ``model`` the array or
    system to stamp; ``data`` maps the data files of signals (their paths as given on the
    client) to ``(name in the bundle, text)``."""

    files: tuple
    main: str
    model: str
    data: tuple = field(default=())

    @staticmethod
    def of(model: "cellarray.Model", signals: Sequence[Any] = ()) -> "Bundle":
        """Pack ``model`` (its file and imports) and the data files the signal texts in
        ``signals`` read."""
        origin = model._origin
        files = [(os.path.abspath(p), t) for p, t in model.files if os.path.isabs(p)]
        if origin[0] == "file":
            main_abs = os.path.abspath(origin[1])
            main_text = dict(files).get(main_abs)
            if main_text is None:
                with open(main_abs, encoding="utf-8") as f:
                    main_text = f.read()
        else:
            _, main_text, name, folder = origin
            main_abs = os.path.join(os.path.abspath(folder), "__main__.cell")
        others = [(p, t) for p, t in files if p != main_abs]
        root = os.path.commonpath([os.path.dirname(main_abs)] + [os.path.dirname(p) for p, _ in others])
        packed = [(os.path.relpath(main_abs, root), main_text)] + [(os.path.relpath(p, root), t) for p, t in others]
        data = []
        for text in signals:
            for m in _DATA.finditer(text):
                path = m.group(2)
                if path not in dict(data):
                    with open(path, encoding="utf-8") as f:
                        data.append((path, (f"data/{len(data)}_{os.path.basename(path)}", f.read())))
        return Bundle(tuple(packed), packed[0][0], model.name, tuple(data))

    def key(self) -> str:
        h = hashlib.sha256()
        for part in (self.model, self.main, *itertools.chain.from_iterable(self.files)):
            h.update(part.encode())
            h.update(b"\0")
        for path, (name, text) in self.data:
            h.update(f"{path}\0{name}\0{text}\0".encode())
        return h.hexdigest()

    def open(self) -> tuple:
        """On a worker: ``(model, folder)``, the model compiled in this process's private
        copy of the bundle, once per bundle (cached)."""
        key = self.key()
        if key not in _CACHE:
            folder = tempfile.mkdtemp(prefix="cellarray-bundle-")
            for rel, text in list(self.files) + [d for _, d in self.data]:
                path = os.path.join(folder, rel)
                os.makedirs(os.path.dirname(path), exist_ok=True)
                with open(path, "w", encoding="utf-8") as f:
                    f.write(text)
            _COMPILES[key] = _COMPILES.get(key, 0) + 1
            _CACHE[key] = (cellarray.load(os.path.join(folder, self.main), self.model), folder)
        return _CACHE[key]

    def signal(self, text: str, folder: str) -> str:
        """A signal text with its data files' paths pointing into the worker's copy."""
        names = dict(self.data)

        def swap(m):
            name = names.get(m.group(2))
            return m.group(0) if name is None else f"{m.group(1)}({os.path.join(folder, name[0])}"

        return _DATA.sub(swap, text)

    def inputs(self, inputs: Optional[Mapping[str, Any]], all_inputs: Any, folder: str) -> tuple:
        """``inputs`` and ``all_inputs`` with every signal text's data files in the worker's
        copy (:meth:`signal`)."""
        local = lambda v: self.signal(v, folder) if isinstance(v, str) else v
        return (None if inputs is None else {k: local(v) for k, v in inputs.items()}), local(all_inputs)


# per worker process: compiled bundles, and how often each was compiled (for tests)
_CACHE: dict = {}
_COMPILES: dict = {}


def compiles() -> dict:
    """How many times this process compiled each bundle (run it on the workers with
    ``client.run(cellarray.dask.compiles)``)."""
    return dict(_COMPILES)


def _texts(*specs) -> list:
    out = []
    for s in specs:
        if isinstance(s, str):
            out.append(s)
        elif isinstance(s, Mapping):
            out.extend(v for v in s.values() if isinstance(v, str))
    return out


def _run(bundle: Bundle, sim: dict, params: dict, inputs: Optional[dict], all_inputs: Any, summary: Optional[Callable]) -> tuple:
    model, folder = bundle.open()
    inputs, all_inputs = bundle.inputs(inputs, all_inputs, folder)
    r = model.simulate(inputs=inputs, all_inputs=all_inputs, params=params, **sim)
    values = summary(r) if summary is not None else {name: float(col[-1]) for name, col in r.outputs.items()}
    return tuple(float(values[k]) for k in values), tuple(values)


def _runs_of(params) -> list:
    """A grid ``{name: [values…]}`` (every combination, the last name varying fastest) or a
    list of ``{name: value}``."""
    if isinstance(params, Mapping):
        names = list(params)
        for n in names:
            if isinstance(params[n], (str, bytes)) or not hasattr(params[n], "__iter__"):
                raise TypeError(f"grid param `{n}`: expected a list of values, not {type(params[n]).__name__}")
        return [dict(zip(names, combo)) for combo in itertools.product(*(list(params[n]) for n in names))]
    runs = [dict(p) for p in params]
    if not runs:
        raise ValueError("no runs: give a grid {name: [values…]} or a non-empty list of {name: value}")
    return runs


def grid(
    client,
    model: "cellarray.Model",
    params,
    *,
    t_end: float,
    dt: Optional[float] = None,
    method: Optional[str] = None,
    rtol: Optional[float] = None,
    atol: Optional[float] = None,
    inputs: Optional[Mapping[str, Any]] = None,
    all_inputs: Any = None,
    every: int = 1,
    summary: Optional[Callable] = None,
) -> np.ndarray:
    """Simulate ``model`` (a :class:`cellarray.Model`, or a :class:`Bundle` packed before)
    once per run of ``params`` (a grid ``{name: [values…]}`` or a list of ``{name: value}``)
    on the cluster, all with the same inputs and integrator settings
    (those of :meth:`cellarray.Model.simulate`). Returns a structured array, one row per run
    in run order: the params, then ``summary(result)`` (a dict of numbers; default: the
    final value of every output)."""
    runs = _runs_of(params)
    if isinstance(model, Bundle):
        bundle = model
    else:
        for p in runs:
            unknown = [k for k in p if k not in model.params]
            if unknown:
                raise ValueError(f"{model.name} has no tunable param `{unknown[0]}`; its params are: {', '.join(model.params) or '(none)'}")
        bundle = Bundle.of(model, _texts(inputs, all_inputs))
    sim = dict(t_end=t_end, dt=dt, method=method, rtol=rtol, atol=atol, every=every)
    futures = [client.submit(_run, bundle, sim, p, inputs, all_inputs, summary, pure=False) for p in runs]
    results = client.gather(futures)
    names = list(runs[0])
    columns = results[0][1]
    dtype = np.dtype([(n, "f8") for n in names] + [(c, "f8") for c in columns])
    table = np.empty(len(runs), dtype=dtype)
    for i, (p, (values, _)) in enumerate(zip(runs, results)):
        table[i] = tuple(float(p[n]) for n in names) + values
    return table


def _table_part(n, cell, cells, mass, start, end):
    return cellarray._table(n, cell, cells, mass, str(start), str(end))


def topology_table(client, n: int, *, cell: str = "Spring", cells=None, mass: float = 1.0, tasks: Optional[int] = None) -> np.ndarray:
    """:func:`cellarray.topology_table` of every topology with ``n`` cells, split into
    ``tasks`` contiguous ranges of the list (default: four per worker), one task each; the
    parts are joined in list order, so the table equals the serial one."""
    total = cellarray.count_topologies(n)
    if tasks is None:
        tasks = 4 * max(1, len(client.scheduler_info().get("workers", {})))
    tasks = max(1, min(int(tasks), total))
    cells_src = cellarray._cell_source(cells)
    bounds = [total * k // tasks for k in range(tasks + 1)]
    futures = [client.submit(_table_part, n, cell, cells_src, float(mass), a, b, pure=False) for a, b in zip(bounds, bounds[1:])]
    parts = client.gather(futures)
    width = max(p.dtype["fingerprint"].itemsize // 4 for p in parts)
    dtype = np.dtype([("fingerprint", f"U{width}")] + [(c, "f8") for c in cellarray.TOPOLOGY_COLUMNS], metadata={"failed": sum(p.dtype.metadata["failed"] for p in parts)})
    return np.concatenate([p.astype(dtype) for p in parts]).astype(dtype)


def _mc_run(bundle: Bundle, sim: dict, run: dict, world: list, action: list) -> tuple:
    model, folder = bundle.open()
    inputs, all_inputs = bundle.inputs(run.get("inputs"), run.get("all_inputs"), folder)
    r = model.simulate(inputs=inputs, all_inputs=all_inputs, params=run.get("params"), states=True, record_inputs=True, **sim)
    return np.column_stack([r[c] for c in world]), np.column_stack([r[c] for c in action])


def mc_runs(
    client,
    model: "cellarray.Model",
    runs: Sequence[Mapping[str, Any]],
    *,
    world: Sequence[str],
    action: Sequence[str],
    t_end: float,
    dt: Optional[float] = None,
    method: Optional[str] = None,
    every: int = 1,
    lag: int = 1,
    estimator: str = "binning",
    bins: int = 8,
    k: int = 4,
) -> dict:
    """Simulate each run (a dict of ``inputs``, ``all_inputs`` and ``params``, e.g. the same
    broadcast command with different seeds) on the cluster, take the ``world`` and
    ``action`` columns (outputs, states or inputs by name) of each, and estimate morphological
    computation over all runs (:func:`cellarray.mc`). Returns the estimate, with the runs'
    columns under ``"runs"``."""
    runs = [dict(r) for r in runs]
    if not runs:
        raise ValueError("no runs to simulate")
    if isinstance(model, Bundle):
        bundle = model
    else:
        for c in list(world) + list(action):
            if c not in model.outputs and c not in model.states and c not in model.inputs:
                raise ValueError(f"{model.name} has no output, state or input `{c}`")
        texts = []
        for r in runs:
            texts += _texts(r.get("inputs", {}), r.get("all_inputs"))
        bundle = Bundle.of(model, texts)
    sim = dict(t_end=t_end, dt=dt, method=method, every=every)
    futures = [client.submit(_mc_run, bundle, sim, r, list(world), list(action), pure=False) for r in runs]
    series = client.gather(futures)
    est = cellarray.mc(series, lag=lag, estimator=estimator, bins=bins, k=k)
    est["runs"] = series
    return est
