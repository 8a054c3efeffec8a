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

import itertools
import os
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Protocol, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

import cellarray
from ._bundle import Bundle, compiles

__all__ = ["Bundle", "grid", "topology_table", "mc_runs", "compiles"]


class _Client(Protocol):
    """What the helpers use of a ``distributed.Client``."""

    def submit(self, func: Callable[..., Any], *args: Any, **kwargs: Any) -> Any: ...
    def gather(self, futures: Any) -> Any: ...
    def scheduler_info(self) -> Mapping[str, Any]: ...


#: The runs of :func:`grid`: a grid ``{name: [values…]}`` or a list of ``{name: value}``.
Params = Union[Mapping[str, Iterable[float]], Iterable[Mapping[str, float]]]
#: A run's summary: the result's numbers by name.
Summary = Callable[["cellarray.Result"], Mapping[str, float]]


def _texts(*specs: Any) -> List[str]:
    out: List[str] = []
    for s in specs:
        if isinstance(s, str):
            out.append(s)
        elif isinstance(s, Mapping):
            out.extend(v for v in s.values() if isinstance(v, str))
    return out


def _run(
    bundle: Bundle, sim: Dict[str, Any], params: Dict[str, float], inputs: Optional[Mapping[str, Any]], all_inputs: Any, summary: Optional[Summary]
) -> Tuple[Tuple[float, ...], Tuple[str, ...]]:
    model, folder = bundle.open()
    inputs, all_inputs = bundle.inputs(inputs, all_inputs, folder)
    r = model.simulate(inputs=inputs, all_inputs=all_inputs, params=params, **sim)
    values: Mapping[str, float] = summary(r) if summary is not None else {name: float(col[-1]) for name, col in r.outputs.items()}
    return tuple(float(values[k]) for k in values), tuple(values)


def _runs_of(params: Params) -> List[Dict[str, float]]:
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
    client: _Client,
    model: Union["cellarray.Model", Bundle],
    params: Params,
    *,
    t_end: float,
    dt: Optional[float] = None,
    method: Optional[str] = None,
    rtol: Optional[float] = None,
    atol: Optional[float] = None,
    inputs: Optional[Mapping[str, Any]] = None,
    all_inputs: Any = None,
    every: int = 1,
    summary: Optional[Summary] = None,
) -> npt.NDArray[np.void]:
    """Simulate ``model`` (a :class:`cellarray.Model`, or a :class:`Bundle` packed before)
    once per run of ``params`` (a grid ``{name: [values…]}`` or a list of ``{name: value}``)
    on the cluster, all with the same inputs and integrator settings
    (those of :meth:`cellarray.Model.simulate`). Returns a structured array, one row per run
    in run order: the params, then ``summary(result)`` (a dict of numbers; default: the
    final value of every output)."""
    runs = _runs_of(params)
    cellarray._run_args(t_end, dt, method, rtol, atol, every)
    if summary is not None and not callable(summary):
        raise TypeError(f"summary must be a callable f(result) -> dict of numbers, not {type(summary).__name__}")
    if isinstance(model, Bundle):
        bundle = model
    else:
        for p in runs:
            unknown = [k for k in p if k not in model.params]
            if unknown:
                raise ValueError(f"{model.name} has no tunable param `{unknown[0]}`; its params are: {', '.join(model.params) or '(none)'}")
        bundle = Bundle.of(model, _texts(inputs, all_inputs))
    sim: Dict[str, Any] = dict(t_end=t_end, dt=dt, method=method, rtol=rtol, atol=atol, every=every)
    futures = [client.submit(_run, bundle, sim, p, inputs, all_inputs, summary, pure=False) for p in runs]
    results = client.gather(futures)
    names = list(runs[0])
    columns = results[0][1]
    dtype = np.dtype([(n, "f8") for n in names] + [(c, "f8") for c in columns])
    table = np.empty(len(runs), dtype=dtype)
    for i, (p, (values, _)) in enumerate(zip(runs, results)):
        table[i] = tuple(float(p[n]) for n in names) + values
    return table


def _table_part(
    n: int, cell: str, cells: Optional[Tuple[str, str]], mass: float, start: int, end: int, near: Union[str, "cellarray.Model", None] = None,
) -> npt.NDArray[np.void]:
    target = None if near is None else cellarray._topology_arg("near", near)
    return cellarray._table(n, cell, cells, mass, str(start), str(end), target)


def topology_table(
    client: _Client,
    n: int,
    *,
    cell: str = "Spring",
    cells: Union[str, "os.PathLike[str]", None] = None,
    mass: float = 1.0,
    tasks: Optional[int] = None,
    near: Union[str, "cellarray.Model", None] = None,
) -> npt.NDArray[np.void]:
    """:func:`cellarray.topology_table` of every topology with ``n`` cells (with ``near``,
    the ``distance`` column too), split into ``tasks`` contiguous ranges of the list
    (default: four per worker), one task each; the parts are joined in list order, so the
    table equals the serial one."""
    total = cellarray.count_topologies(n)
    cellarray._check_str("cell", cell)
    cellarray._finite("mass", mass)
    if tasks is not None and (isinstance(tasks, bool) or not isinstance(tasks, (int, np.integer)) or tasks < 1):
        raise ValueError(f"tasks must be a whole number ≥ 1, not {tasks!r}")
    if tasks is None:
        tasks = 4 * max(1, len(client.scheduler_info().get("workers", {})))
    tasks = max(1, min(int(tasks), total))
    cells_src = cellarray._cell_source(cells)
    if near is not None:
        # on the client: the target's type and form, and N within the exact distance's reach
        _table_part(n, cell, cells_src, float(mass), 0, 1, near)
    bounds = [total * k // tasks for k in range(tasks + 1)]
    futures = [client.submit(_table_part, n, cell, cells_src, float(mass), a, b, near, pure=False) for a, b in zip(bounds, bounds[1:])]
    parts = client.gather(futures)
    width = max(p.dtype["fingerprint"].itemsize // 4 for p in parts)
    columns = cellarray.TOPOLOGY_COLUMNS + (() if near is None else ("distance",))
    dtype = np.dtype([("fingerprint", f"U{width}")] + [(c, "f8") for c in columns], metadata={"failed": sum(p.dtype.metadata["failed"] for p in parts)})
    return np.concatenate([p.astype(dtype) for p in parts]).astype(dtype)


def _mc_run(
    bundle: Bundle, sim: Dict[str, Any], run: Mapping[str, Any], world: List[str], action: List[str]
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    model, folder = bundle.open()
    inputs, all_inputs = bundle.inputs(run.get("inputs"), run.get("all_inputs"), folder)
    r = model.simulate(inputs=inputs, all_inputs=all_inputs, params=run.get("params"), record_states=True, record_inputs=True, **sim)
    return np.column_stack([r[c] for c in world]), np.column_stack([r[c] for c in action])


def mc_runs(
    client: _Client,
    model: Union["cellarray.Model", Bundle],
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
) -> Dict[str, Any]:
    """Simulate each run (a dict of ``inputs``, ``all_inputs`` and ``params``, e.g. the same
    broadcast command with different seeds) on the cluster, take the ``world`` and
    ``action`` columns (outputs, states or inputs by name) of each, and estimate morphological
    computation over all runs (:func:`cellarray.mc`). Returns the estimate, with the runs'
    columns under ``"runs"``."""
    runs = [dict(r) for r in runs]
    if not runs:
        raise ValueError("no runs to simulate")
    cellarray._run_args(t_end, dt, method, None, None, every)
    cellarray._mc_args(lag, estimator, bins, k)
    for i, r in enumerate(runs):
        unknown = sorted(set(r) - {"inputs", "all_inputs", "params"})
        if unknown:
            raise ValueError(f"runs[{i}]: unknown key `{unknown[0]}`; a run has `inputs`, `all_inputs` and `params`")
    if isinstance(model, Bundle):
        bundle = model
    else:
        for c in list(world) + list(action):
            if c not in model.output_names and c not in model.state_names and c not in model.input_names:
                raise ValueError(f"{model.name} has no output, state or input `{c}`")
        texts: List[str] = []
        for r in runs:
            texts += _texts(r.get("inputs", {}), r.get("all_inputs"))
        bundle = Bundle.of(model, texts)
    sim: Dict[str, Any] = dict(t_end=t_end, dt=dt, method=method, every=every)
    futures = [client.submit(_mc_run, bundle, sim, r, list(world), list(action), pure=False) for r in runs]
    series = client.gather(futures)
    est = cellarray.mc(series, lag=lag, estimator=estimator, bins=bins, k=k)
    est["runs"] = series
    return est
