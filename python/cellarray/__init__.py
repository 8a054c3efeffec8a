"""cellarray from Python: compile `.cell` models of cellular actuator arrays, simulate them,
linearise and analyse them, enumerate topologies and estimate morphological computation.

The work is done by the same Rust library as the ``cellc`` command line (the native module
``cellarray._native``); this module checks arguments, converts them, and returns NumPy arrays,
SciPy sparse matrices and plain dicts.

>>> import cellarray
>>> m = cellarray.load("examples/thesis6.cell", "Thesis6")
>>> r = m.simulate(1.0, dt=1e-3, all_inputs="step(0.5, 1)")
>>> r.t.shape, r["F_L"].shape          # doctest: +SKIP

Long calls release the GIL and stop with ``KeyboardInterrupt`` on Ctrl-C. Inputs given as
Python callables are the slow path: each call takes the GIL. ``cellarray.dask`` splits
parameter grids, topology sweeps and Monte Carlo runs over a ``dask.distributed`` cluster.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from typing import Any, Callable, Iterator, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import CompileError, LimitWarning, SimulationError, TrimInfeasible

__all__ = [
    "CompileError",
    "SimulationError",
    "LimitWarning",
    "TrimInfeasible",
    "Model",
    "Result",
    "load",
    "loads",
    "topologies",
    "count_topologies",
    "topology_table",
    "TOPOLOGY_COLUMNS",
    "same",
    "mirror",
    "similarity",
    "mc",
]

#: The columns of :func:`topology_table` after ``fingerprint``.
TOPOLOGY_COLUMNS = tuple(_native.topology_columns())

Input = Union[float, str, tuple, Callable[[float], float]]


def load(path: Union[str, os.PathLike], model: str) -> "Model":
    """Compile the ``.cell`` file at ``path`` (its imports relative to its folder) and stamp
    its array or system ``model``. Raises :class:`CompileError` with the located diagnostics
    (``file:line:col``, the source line, a caret) when it does not compile."""
    path = os.fspath(path)
    _check_str("model", model)
    m = Model(_native.load(path, model), ("file", path))
    return m


def loads(text: str, model: str, *, name: str = "<string>", dir: Union[str, os.PathLike] = ".") -> "Model":
    """Compile model text; ``name`` is the file name diagnostics show and ``dir`` the folder
    its imports are relative to."""
    _check_str("text", text)
    _check_str("model", model)
    _check_str("name", name)
    return Model(_native.loads(text, model, name, os.fspath(dir)), ("text", text, name, os.fspath(dir)))


def _check_str(what: str, v: Any) -> None:
    if not isinstance(v, str):
        raise TypeError(f"{what} must be a str, not {type(v).__name__}")


def _finite(what: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise TypeError(f"{what} must be a number, not {type(v).__name__}")
    f = float(v)
    if not math.isfinite(f):
        raise ValueError(f"{what} must be a finite number, not {f}")
    return f


def _sparse(triplets):
    import scipy.sparse

    rows, cols, i, j, v = triplets
    return scipy.sparse.csr_array((np.asarray(v, dtype=float), (np.asarray(i, dtype=np.intp), np.asarray(j, dtype=np.intp))), shape=(rows, cols))


class Result:
    """A simulation: ``t`` (samples), ``y`` (samples × outputs), ``x`` (samples × states, when
    asked for with ``states=True``), ``u`` (samples × inputs, with ``record_inputs=True``),
    and each column by name: ``r["F_L"]``, ``r.outputs``, ``r.states``, ``r.inputs``. The arrays are read-only views of the buffers the run filled (no copy per
    sample); ``np.array(r.y)`` gives a writable copy."""

    def __init__(self, model: "Model", t: np.ndarray, y: np.ndarray, x: Optional[np.ndarray], u: Optional[np.ndarray], stats: dict, final: Optional[list] = None):
        self.model = model
        self._final = final
        self.t = t
        self.y = y
        self.x = x
        self.u = u
        self.stats = stats
        self.outputs = {name: y[:, k] for k, name in enumerate(model.outputs)}
        self.states = {} if x is None else {name: x[:, k] for k, name in enumerate(model.states)}
        self.inputs = {} if u is None else {name: u[:, k] for k, name in enumerate(model.inputs)}

    @property
    def final_state(self) -> dict:
        """The state at the end of the run by name (recorded whether or not ``states=True``):
        ``m.simulate(…, x0=r.final_state)`` goes on from there."""
        return dict(zip(self.model.states, self._final or []))

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "t":
            return self.t
        if name in self.outputs:
            return self.outputs[name]
        if name in self.states:
            return self.states[name]
        if name in self.inputs:
            return self.inputs[name]
        hint = ""
        if self.x is None and name in self.model.states:
            hint = " (it is a state: simulate with states=True)"
        elif self.u is None and name in self.model.inputs:
            hint = " (it is an input: simulate with record_inputs=True)"
        raise KeyError(f"{self.model.name} has no output `{name}`{hint}; its outputs are: {', '.join(self.model.outputs)}")

    def __repr__(self) -> str:
        return f"<cellarray.Result {self.model.name}: {len(self.t)} samples of {len(self.model.outputs)} outputs, t = 0…{self.stats['t_end']}>"


class Model:
    """A compiled and stamped model (an array or a system of a ``.cell`` file)."""

    def __init__(self, native, origin):
        self._native = native
        self._origin = origin
        if native.warnings:
            warnings.warn(native.warnings, stacklevel=3)

    # --- names
    @property
    def name(self) -> str:
        return self._native.name

    @property
    def states(self) -> list:
        return self._native.states

    @property
    def inputs(self) -> list:
        return self._native.inputs

    @property
    def outputs(self) -> list:
        return self._native.outputs

    @property
    def controls(self) -> list:
        """The control inputs (one per group): the last inputs."""
        n = self._native.n_controls
        return self.inputs[len(self.inputs) - n:] if n else []

    @property
    def params(self) -> dict:
        """The tunable params and their defaults."""
        return dict(self._native.params)

    @property
    def x0(self) -> np.ndarray:
        """The initial state."""
        return np.array(self._native.x0)

    @property
    def is_linear(self) -> bool:
        return self._native.is_linear

    @property
    def files(self) -> list:
        """``(path, text)`` of every file the model was read from, its own first."""
        return self._native.files

    def __repr__(self) -> str:
        return f"<cellarray.Model {self.name}: {len(self.states)} states, {len(self.inputs)} inputs, {len(self.outputs)} outputs>"

    # --- equations
    def matrices(self) -> dict:
        """``{"A", "B", "C", "D"}`` as ``scipy.sparse.csr_array``: ``dx = A x + B u (+ the
        nonlinear remainders, not in these)``, ``y = C x + D u``."""
        a, b, c, d = self._native.matrices()
        return {"A": _sparse(a), "B": _sparse(b), "C": _sparse(c), "D": _sparse(d)}

    def linearize(self, x: Any = None, u: Any = None, t: float = 0.0) -> dict:
        """The linearisation at an operating point: ``{"A", "B", "C", "D"}`` (sparse) and
        ``"operating_point"`` ``{"t", "x", "u", "dx", "y"}``. ``x`` defaults to the initial
        state and ``u`` to zeros; each may be an array of every value or a dict of names
        (the rest keep their default)."""
        t = _finite("t", t)
        xv = self._point("state", self.states, x, self.x0)
        uv = self._point("input", self.inputs, u, np.zeros(len(self.inputs)))
        r = self._native.linearize(t, xv.tolist(), uv.tolist())
        op = {"t": r["t"], "x": dict(zip(self.states, r["x"])), "u": dict(zip(self.inputs, r["u"])), "dx": np.array(r["dx"]), "y": np.array(r["y"])}
        return {"A": _sparse(r["A"]), "B": _sparse(r["B"]), "C": _sparse(r["C"]), "D": _sparse(r["D"]), "operating_point": op}

    def _point(self, what: str, names: list, v: Any, default: np.ndarray) -> np.ndarray:
        out = np.array(default, dtype=float)
        if v is None:
            return out
        if isinstance(v, Mapping):
            for k, val in v.items():
                if k not in names:
                    raise ValueError(f"{self.name} has no {what} `{k}`; its {what}s are: {', '.join(names) or '(none)'}")
                out[names.index(k)] = _finite(f"{what} `{k}`", val)
            return out
        arr = np.asarray(v, dtype=float).ravel()
        if arr.shape != out.shape:
            raise ValueError(f"{what}s: expected {len(names)} values (one per {what}), got {arr.size}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{what}s must be finite numbers")
        return arr

    def analyze(self, pmf: Optional[float] = None) -> dict:
        """The static, stochastic and robustness properties (thesis ch. 5) as the dict of
        ``cellc analyze --format json``: stiffness, max_force, free_displacement, travel,
        mclu, critical_cell (1-based), wfff, sensitivity, broadcast, recruitment… and, with
        ``pmf=p``, the exact probability mass function of the tension."""
        if pmf is not None:
            pmf = _finite("pmf", pmf)
        return json.loads(self._native.analyze(pmf))

    def trim(
        self,
        hold: Mapping,
        free: Union[str, Sequence[str]],
        *,
        bounds: tuple = (0.0, 1.0),
        u_des: float = 0.0,
        inputs: Optional[Mapping] = None,
        params: Optional[Mapping] = None,
    ) -> dict:
        """An equilibrium posture, as ``cellc trim``: the coordinates (or states) in ``hold``
        held at their values (a number, or a text in degrees such as ``"76.4deg"``; a
        coordinate's rate is held at 0), every other state where its derivative vanishes, and
        the ``free`` inputs (names or ``"*.u"``-style patterns) within ``bounds`` chosen
        nearest ``u_des``: min Σ (u_i − u_des)². ``inputs`` fixes other inputs (default 0),
        ``params`` sets tunable params. Returns the dict of ``cellc trim --format json``
        (``"inputs"``, ``"states"``, ``"free"``, ``"at_bounds"``, ``"objective"``,
        ``"residual"``…), which ``simulate(x0=…)`` takes. Raises :class:`TrimInfeasible` when
        no inputs in the bounds hold the posture, ``KeyError`` for an unknown name and
        ``ValueError`` for a value out of range (a coordinate outside its limits)."""
        if not isinstance(hold, Mapping):
            raise TypeError(f"hold must be a dict of coordinate or state names to values, not {type(hold).__name__}")
        held = []
        for k, v in hold.items():
            _check_str("a held name", k)
            name, value, deg = _start_value(k, v, "hold")
            held.append((name, value, deg))
        if isinstance(free, str):
            free = [free]
        for f in free:
            _check_str("a free input", f)
        try:
            lo, hi = bounds
        except (TypeError, ValueError):
            raise ValueError(f"bounds must be two numbers (low, high), not {bounds!r}") from None
        lo, hi = _finite("bounds[0]", lo), _finite("bounds[1]", hi)
        u_des = _finite("u_des", u_des)
        fixed = [(str(k), _finite(f"inputs[{k!r}]", v)) for k, v in (inputs or {}).items()]
        ps = [(str(k), _finite(f"params[{k!r}]", v)) for k, v in (params or {}).items()]
        return json.loads(self._native.trim(held, [f.strip() for f in free], (lo, hi), u_des, fixed, ps))

    def topology(self) -> Optional[str]:
        """This array's fingerprint (``None`` when it is not layered)."""
        fp = self._native.topology()
        return fp or None

    # --- simulation
    def simulate(
        self,
        t_end: float,
        dt: Optional[float] = None,
        *,
        method: Optional[str] = None,
        rtol: Optional[float] = None,
        atol: Optional[float] = None,
        inputs: Optional[Mapping[str, Input]] = None,
        all_inputs: Optional[Input] = None,
        params: Optional[Mapping[str, float]] = None,
        every: int = 1,
        states: bool = False,
        record_inputs: bool = False,
        x0: Any = None,
    ) -> Result:
        """Integrate from the initial state (or ``x0``) over ``[0, t_end]``, as ``cellc
        simulate`` does.

        ``method``: ``"rk4"`` (default when ``dt`` is given without tolerances), ``"dopri5"``
        (adaptive; ``dt`` is then the output interval, default ``t_end/1000``; ``rtol``
        1e-6, ``atol`` 1e-9) or ``"trapezoid"`` (implicit, fixed ``dt``).

        ``inputs`` maps input names to a number, a signal text (``"step(0.1, 1)"``,
        ``"sine(0.5, 2, 0)"``, ``"table(profile.csv)"`` … the forms of the CLI), a ``(t, v)``
        pair of arrays (linear between the points, held beyond them), or a callable
        ``f(t) -> float`` (the slow path: it is called with the GIL at every evaluation).
        ``all_inputs`` drives every control input (group); ``inputs`` overrides it per name.
        Inputs not given stay 0. ``params`` sets tunable params for this run. ``every=K``
        keeps every K-th step; ``states=True`` records the states too, ``record_inputs=True``
        the inputs' values at the samples.

        ``x0`` starts the run elsewhere: a dict of state names to values (a coordinate's name,
        ``"psi"``, sets its position ``"psi.q"``; a value may be a text in degrees,
        ``"76.4deg"``), a trim result or anything dict-like with a ``"states"`` dict in it, a
        path to a posture JSON file (what ``cellc trim --format json`` and ``cellc simulate
        --final-state`` write), or an array of every state's value. States not given keep
        their initial values; an unknown name raises ``KeyError`` (with a near name when
        there is one), a value that is not finite or a coordinate outside its limits
        ``ValueError``. ``r.final_state`` is the end of the run in the form ``x0`` takes.
        A coordinate that leaves its limits gives a :class:`LimitWarning` (the first time for
        each: its name, its limits, the time and the value, checked at the recorded samples).
        """
        t_end = _finite("t_end", t_end)
        if t_end <= 0:
            raise ValueError(f"t_end must be a positive time, not {t_end}")
        if dt is not None:
            dt = _finite("dt", dt)
            if dt <= 0:
                raise ValueError(f"dt must be a positive step, not {dt}")
        if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
            raise ValueError(f"every must be a whole number ≥ 1 (1 keeps every step), not {every!r}")
        if method is not None:
            _check_str("method", method)
        rtol_v = None if rtol is None else _finite("rtol", rtol)
        atol_v = None if atol is None else _finite("atol", atol)
        signals = self._signals(inputs, all_inputs)
        ps = []
        for k, v in (params or {}).items():
            _check_str("a param name", k)
            ps.append((k, _finite(f"param `{k}`", v)))
        start = self._start(x0)
        tb, yb, xb, ub, stats, final = self._native.simulate(
            t_end, method, dt, rtol_v, atol_v, int(every), signals, ps, bool(states), bool(record_inputs), start
        )
        t = np.frombuffer(tb, dtype=np.float64)
        y = np.frombuffer(yb, dtype=np.float64).reshape(len(t), len(self.outputs))
        x = None if xb is None else np.frombuffer(xb, dtype=np.float64).reshape(len(t), len(self.states))
        u = None if ub is None else np.frombuffer(ub, dtype=np.float64).reshape(len(t), len(self.inputs))
        return Result(self, t, y, x, u, stats, final)

    def _start(self, x0: Any) -> Optional[list]:
        """``x0`` as ``[(name, value, in degrees)]`` for the runtime's one check of start
        values (names, finiteness, joint limits)."""
        if x0 is None:
            return None
        if isinstance(x0, (str, os.PathLike)):
            _, _, values, _ = _native.read_posture(os.fspath(x0))
            return [(n, v, False) for n, v in values]
        if isinstance(x0, Mapping) or (hasattr(x0, "keys") and hasattr(x0, "__getitem__")):
            if "states" in x0 and (isinstance(x0["states"], Mapping) or hasattr(x0["states"], "keys")):
                x0 = x0["states"]
            out = []
            for k in x0.keys():
                if not isinstance(k, str):
                    raise TypeError(f"x0: a state name must be a str, not {type(k).__name__} ({k!r})")
                out.append(_start_value(k, x0[k]))
            return out
        try:
            arr = np.asarray(x0, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(
                f"x0 must be a dict of state names to values, a trim result, a posture file's path or an array of "
                f"{len(self.states)} values, not {type(x0).__name__}"
            ) from None
        if arr.ndim != 1 or arr.size != len(self.states):
            raise ValueError(f"x0: an array needs one value per state, {len(self.states)}, not shape {arr.shape}")
        return [(n, float(v), False) for n, v in zip(self.states, arr.tolist())]

    def _signals(self, inputs, all_inputs) -> list:
        specs = {}
        if all_inputs is not None:
            if not self.controls:
                warnings.warn(f"{self.name} has no control inputs; all_inputs drives nothing", stacklevel=3)
            for name in self.controls:
                specs[name] = _input_spec(name, all_inputs)
        if inputs is not None:
            if not isinstance(inputs, Mapping):
                raise TypeError(f"inputs must be a dict of input names to signals, not {type(inputs).__name__}")
            for name, v in inputs.items():
                _check_str("an input name", name)
                if name not in self.inputs:
                    raise ValueError(f"{self.name} has no input `{name}`; its inputs are: {', '.join(self.inputs) or '(none)'}")
                specs[name] = _input_spec(name, v)
        return [(self.inputs.index(name), spec) for name, spec in specs.items()]


def _start_value(name: str, v: Any, what: str = "x0") -> tuple:
    """``(name, value, in degrees)`` of one start value: a number, or a text such as
    ``"76.4deg"`` (degrees) or ``"1.3rad"``; finiteness and limits are checked natively."""
    if isinstance(v, str):
        text = v.strip()
        for suffix, scale, deg in (("deg", math.pi / 180.0, True), ("rad", 1.0, False)):
            if text.endswith(suffix):
                try:
                    return (name, float(text[: -len(suffix)]) * scale, deg)
                except ValueError:
                    break
        raise ValueError(f"{what}: state `{name}`: {v!r} is not a number (a text value is degrees, '76.4deg', or radians, '1.3rad')")
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise TypeError(f"{what}: state `{name}` must be a number, not {type(v).__name__}")
    return (name, float(v), False)


def _input_spec(name: str, v: Any) -> tuple:
    """The tagged form the native module takes: ``("const", v)``, ``("text", s)``,
    ``("table", t, v)`` or ``("call", f)``."""
    if isinstance(v, str):
        return ("text", v)
    if isinstance(v, bool):
        raise TypeError(f"input `{name}`: a bool is not a signal; give a number")
    if isinstance(v, (int, float, np.integer, np.floating)):
        return ("const", _finite(f"input `{name}`", v))
    if isinstance(v, tuple) and len(v) == 2:
        t = np.asarray(v[0], dtype=float).ravel()
        vals = np.asarray(v[1], dtype=float).ravel()
        if t.size == 0 or t.size != vals.size:
            raise ValueError(f"input `{name}`: a (t, v) signal needs as many values as times, at least one (got {t.size} and {vals.size})")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(vals))):
            raise ValueError(f"input `{name}`: the (t, v) signal has values that are not finite")
        if np.any(np.diff(t) <= 0):
            k = int(np.argmax(np.diff(t) <= 0))
            raise ValueError(f"input `{name}`: times must increase ({t[k + 1]} after {t[k]})")
        return ("table", t.tolist(), vals.tolist())
    if callable(v):
        return ("call", v)
    raise TypeError(
        f"input `{name}`: expected a number, a signal text such as 'step(0.1, 1)', a (t, v) pair of arrays "
        f"or a callable f(t), not {type(v).__name__}"
    )


# --- topologies

def _index(what: str, v: Any) -> Optional[str]:
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
        raise ValueError(f"{what} must be a whole number ≥ 0, not {v!r}")
    return str(int(v))


def _cells(n: Any) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise TypeError(f"the number of cells must be a whole number, not {type(n).__name__}")
    return int(n)


def count_topologies(n: int) -> int:
    """How many topologies (fingerprints) there are with ``n`` cells (combinatorial, instant)."""
    return int(_native.count_topologies(_cells(n)))


def topologies(n: int, start: int = 0, end: Optional[int] = None) -> Iterator[str]:
    """The fingerprints of ``n`` cells in the deterministic order of ``cellc enumerate``,
    from index ``start`` to ``end`` (default: the last), one at a time."""
    return _native.topologies(_cells(n), _index("start", start), _index("end", end))


def topology_table(
    n: int,
    *,
    cell: str = "Spring",
    cells: Union[str, os.PathLike, None] = None,
    mass: float = 1.0,
    start: int = 0,
    end: Optional[int] = None,
) -> np.ndarray:
    """The static properties of every topology with ``n`` cells (``cellc enumerate N
    --analyze``), in parallel, as a NumPy structured array in list order: ``fingerprint``
    and the :data:`TOPOLOGY_COLUMNS`. ``cell`` is the cell at every position (``"Spring"``,
    the forced unit spring of the thesis's Fig. 33, or e.g. ``"Hill(k = 2)"``); ``cells`` a
    ``.cell`` file (or text) with the cell types it may name. Topologies that cannot be
    analysed are left out (``table.dtype.metadata["failed"]`` counts them)."""
    _check_str("cell", cell)
    return _table(_cells(n), cell, _cell_source(cells), _finite("mass", mass), _index("start", start), _index("end", end))


def _cell_source(cells) -> Optional[tuple]:
    if cells is None:
        return None
    if isinstance(cells, os.PathLike) or (isinstance(cells, str) and "{" not in cells):
        path = os.fspath(cells)
        with open(path, encoding="utf-8") as f:
            return (path, f.read())
    _check_str("cells", cells)
    return ("<cells>", cells)


def _table(n, cell, cells, mass, start, end) -> np.ndarray:
    fps, values, failed = _native.topology_table(n, start or "0", end, cell, cells, mass)
    width = max((len(f) for f in fps), default=1)
    dtype = np.dtype([("fingerprint", f"U{width}")] + [(c, "f8") for c in TOPOLOGY_COLUMNS], metadata={"failed": failed})
    table = np.empty(len(fps), dtype=dtype)
    table["fingerprint"] = fps
    v = np.frombuffer(values, dtype=np.float64).reshape(len(fps), len(TOPOLOGY_COLUMNS))
    for k, c in enumerate(TOPOLOGY_COLUMNS):
        table[c] = v[:, k]
    return table


def _topology_arg(what: str, v: Any):
    if isinstance(v, Model):
        return v._native
    if isinstance(v, str):
        return v
    raise TypeError(f"{what} must be a fingerprint (str) or an array Model, not {type(v).__name__}")


def same(a: Union[str, Model], b: Union[str, Model]) -> str:
    """``"identical"`` (b is a with masses and cells renumbered), ``"mirror"`` (b is a turned
    end for end) or ``"neither"``; each is a fingerprint or an array :class:`Model`."""
    return _native.same(_topology_arg("a", a), _topology_arg("b", b))


def mirror(a: Union[str, Model]) -> Optional[str]:
    """The fingerprint of the mirror image (the array turned end for end); ``None`` when the
    mirror image is not layered."""
    return _native.mirror(_topology_arg("a", a))


def similarity(a: Union[str, Model], b: Union[str, Model]) -> dict:
    """The thesis's similarity distance of two arrays (fingerprints or array models
    of one cell type), as ``cellc similarity --format json`` gives it: ``distance``, ``root``
    (the best common root's fingerprint) and, for ``a`` and ``b``, ``root_cells``, ``grown``
    and ``steps`` (from the root to the array, in words). Identical arrays are at 0, mirror
    images at 1; each array has at most 16 cells."""
    return json.loads(_native.similarity(_topology_arg("a", a), _topology_arg("b", b)))


# --- morphological computation

def _columns(what: str, run: int, a: Any) -> list:
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ValueError(f"run {run + 1}: {what} must be a 1-D array or a 2-D array (samples × columns), not {arr.ndim}-D")
    return [np.ascontiguousarray(arr[:, k]).tolist() for k in range(arr.shape[1])]


def mc(runs: Sequence[tuple], *, lag: int = 1, estimator: str = "binning", bins: int = 8, k: int = 4) -> dict:
    """Morphological computation (the Haeufle et al. supplement's eqs 1–7) from runs of
    ``(world, action)``, each an array of samples × columns (or 1-D for one column); pairs
    (W, W') are formed inside each run, ``lag`` samples apart. ``estimator``: ``"binning"``
    (``bins`` per column) or ``"knn"`` (``k`` neighbours). Returns mc_w_bits,
    mc_w_normalised, mc_a_bits, mc_a_normalised, world_states, samples (and occupancy for
    binning)."""
    if isinstance(runs, tuple) and len(runs) == 2 and not isinstance(runs[0], tuple):
        runs = [runs]
    cols = [(_columns("world", i, w), _columns("action", i, a)) for i, (w, a) in enumerate(runs)]
    for name, v in (("lag", lag), ("bins", bins), ("k", k)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise ValueError(f"{name} must be a whole number, not {v!r}")
    return _native.mc(cols, int(lag), estimator, int(bins), int(k))
