"""cellarray from Python: compile `.cell` models of cellular actuator arrays, simulate them,
linearise and analyse them, enumerate topologies and estimate morphological computation.

The work is done by the same Rust library as the ``cellc`` command line (the native module
``cellarray._native``); this module checks arguments, converts them, and returns NumPy arrays,
SciPy sparse matrices and plain dicts.

>>> import cellarray
>>> m = cellarray.load("examples/thesis6.cell", "Thesis6")
>>> r = m.simulate(1.0, dt=1e-3, all_inputs="step(0.5, 1)")
>>> r.t.shape, r["F_L"].shape          # doctest: +SKIP

Names and values follow one scheme: a list of names is a ``*_names`` tuple
(``Model.state_names``, ``input_names``, ``output_names``, ``control_names``,
``param_names``); several values with names are a :class:`Named` mapping (name → value)
that is also one NumPy array in name order (``Result.outputs``, ``Result.states``,
``Result.inputs``, and the operating point of :meth:`Model.linearize`); ``record_states`` and
``record_inputs`` ask a run to keep states and inputs. The spellings of 0.x before this
(``Model.states`` for names, ``simulate(states=True)``) still work for one release and warn
with a ``DeprecationWarning``.

Models and results pickle (a model as its bundled source text), so they go to
``multiprocessing`` workers, joblib and Dask tasks as they are.

Long calls release the GIL and stop with ``KeyboardInterrupt`` on Ctrl-C. Inputs given as
Python callables are the slow path: each call takes the GIL. ``cellarray.dask`` splits
parameter grids, topology sweeps and Monte Carlo runs over a ``dask.distributed`` cluster.
"""

from __future__ import annotations

import errno
import json
import math
import os
import warnings
from typing import TYPE_CHECKING, Any, Callable, Dict, Iterator, List, Mapping, NamedTuple, Optional, Sequence, Tuple, Type, TypeVar, Union, cast

import numpy as np
import numpy.typing as npt

from . import _native
from ._bundle import Bundle
from ._named import Named, deprecated
from ._native import CompileError, LimitWarning, SimulationError, TrimInfeasible

if TYPE_CHECKING:
    import pandas
    import scipy.sparse
    from matplotlib.axes import Axes

#: The package's version (the workspace's, as ``cellc --version`` prints it).
__version__: str = _native.__version__

__all__ = [
    "__version__",
    "CompileError",
    "Diagnostic",
    "Named",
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

Input = Union[float, str, Tuple[npt.ArrayLike, npt.ArrayLike], Callable[[float], float]]

#: What ``simulate(x0=…)`` takes: a dict of state names to values, a trim result (or
#: anything dict-like with a ``"states"`` dict), a posture file's path, or an array.
Start = Union[Mapping[str, Any], str, "os.PathLike[str]", npt.ArrayLike]

_T = TypeVar("_T")


class Diagnostic(NamedTuple):
    """One diagnostic of a :class:`CompileError` (``e.diagnostics``): ``severity``
    (``"error"`` or ``"warning"``), ``code`` (``"E0101"``…, ``cellc explain CODE`` explains
    it; ``None`` for a stamping failure with no code), ``message``, where its primary label
    is (``file``, 1-based ``line`` and ``column``; ``None`` when no one place is the cause),
    and its ``help:``/``note:`` lines."""

    severity: str
    code: Optional[str]
    message: str
    file: Optional[str]
    line: Optional[int]
    column: Optional[int]
    notes: Tuple[str, ...]


def _compiled(call: Callable[[], _T]) -> _T:
    """``call()``, its :class:`CompileError` given ``diagnostics`` as :class:`Diagnostic` tuples."""
    try:
        return call()
    except CompileError as e:
        raw = getattr(e, "diagnostics", ())
        e.diagnostics = [Diagnostic(sev, code, msg, file, line, col, tuple(notes)) for sev, code, msg, file, line, col, notes in raw]
        raise


def _max_cells(v: Any) -> Optional[int]:
    """The expansion limit: ``v``, else ``CELLC_MAX_CELLS`` (as the CLI reads it), else
    ``None`` (the compiler's default, a million cells and masses)."""
    if v is None:
        env = os.environ.get("CELLC_MAX_CELLS")
        if env is None:
            return None
        if not env.strip().isdigit():
            raise ValueError(f"CELLC_MAX_CELLS={env!r} is not a count; give a whole number like 10000000, or unset it")
        return int(env)
    if isinstance(v, bool) or not isinstance(v, int):
        raise TypeError(f"max_cells must be an int, not {type(v).__name__}")
    if v < 0 or v >= 2**64:
        raise ValueError(f"max_cells must be a count from 0 to 2**64 - 1, not {v}")
    return v


def load(path: Union[str, "os.PathLike[str]"], model: Optional[str] = None, *, max_cells: Optional[int] = None) -> "Model":
    """Compile the ``.cell`` file at ``path`` (its imports relative to its folder) and stamp
    its array or system ``model`` — by default the file's one system, or with no system its
    one array (a file with several asks for the name). Raises ``FileNotFoundError`` or
    ``IsADirectoryError`` for a path that is not a file, and :class:`CompileError` with the
    located diagnostics (its text: ``file:line:col``, the source line, a caret; its
    ``diagnostics``: :class:`Diagnostic` tuples) when it does not compile. An array or
    system that expands (every macro-cell expanded) to more than ``max_cells`` cells and
    masses is refused (E0130) before it is built; the limit is ``CELLC_MAX_CELLS`` when
    that is set, else a million, and a pickled model carries its own."""
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a str or os.PathLike, not {type(path).__name__}")
    path = os.fspath(path)
    if model is not None:
        _check_str("model", model)
    if os.path.isdir(path):
        raise IsADirectoryError(errno.EISDIR, "a folder, not a .cell file", path)
    if not os.path.exists(path):
        raise FileNotFoundError(errno.ENOENT, "no such .cell file", path)
    limit = _max_cells(max_cells)
    native = _compiled(lambda: _native.load(path, model, limit))
    return Model(native, ("file", path), limit)


def loads(
    text: str, model: Optional[str] = None, *, name: str = "<string>", dir: Union[str, "os.PathLike[str]"] = ".",
    max_cells: Optional[int] = None,
) -> "Model":
    """Compile model text; ``name`` is the file name diagnostics show and ``dir`` the folder
    its imports are relative to; ``model`` and ``max_cells`` as for :func:`load`."""
    _check_str("text", text)
    if model is not None:
        _check_str("model", model)
    _check_str("name", name)
    folder = os.fspath(dir)
    limit = _max_cells(max_cells)
    native = _compiled(lambda: _native.loads(text, model, name, folder, limit))
    return Model(native, ("text", text, name, folder), limit)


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


def _sparse(triplets: _native.Triplets) -> "scipy.sparse.csr_array":
    import scipy.sparse

    rows, cols, i, j, v = triplets
    return scipy.sparse.csr_array((np.asarray(v, dtype=float), (np.asarray(i, dtype=np.intp), np.asarray(j, dtype=np.intp))), shape=(rows, cols))


class Result:
    """A simulation: ``t`` (samples), ``y`` (samples × outputs), ``x`` (samples × states, when
    asked for with ``record_states=True``), ``u`` (samples × inputs, with
    ``record_inputs=True``); by name through :class:`Named` mappings ``r.outputs``,
    ``r.states``, ``r.inputs``, or any of them as ``r["F_L"]``. The arrays are read-only views
    of the buffers the run filled (no copy per sample); ``np.array(r.y)`` gives a writable
    copy. A result pickles with its model."""

    def __init__(
        self,
        model: "Model",
        t: npt.NDArray[np.float64],
        y: npt.NDArray[np.float64],
        x: Optional[npt.NDArray[np.float64]],
        u: Optional[npt.NDArray[np.float64]],
        stats: Dict[str, Any],
        final: Optional[List[float]] = None,
    ) -> None:
        self.model = model
        self._final = list(final or [])
        self.t = t
        self.y = y
        self.x = x
        self.u = u
        self.stats = stats
        for a in (t, y, x, u):
            if a is not None:
                a.flags.writeable = False
        self.outputs = Named(model.output_names, y, "output")
        empty = np.empty((len(t), 0))
        self.states = Named(model.state_names if x is not None else (), empty if x is None else x, "recorded state")
        self.inputs = Named(model.input_names if u is not None else (), empty if u is None else u, "recorded input")

    def __reduce__(self) -> Tuple[Type[Result], Tuple[Any, ...]]:
        return (Result, (self.model, np.array(self.t), np.array(self.y), _copy(self.x), _copy(self.u), dict(self.stats), list(self._final)))

    @property
    def final_state(self) -> Dict[str, float]:
        """The state at the end of the run by name (recorded whether or not
        ``record_states=True``): ``m.simulate(…, x0=r.final_state)`` goes on from there."""
        return dict(zip(self.model.state_names, self._final))

    def __getitem__(self, name: str) -> npt.NDArray[np.float64]:
        if name == "t":
            return self.t
        for named in (self.outputs, self.states, self.inputs):
            if name in named:
                return np.asarray(named[name])
        hint = ""
        if self.x is None and name in self.model.state_names:
            hint = " (it is a state: simulate with record_states=True)"
        elif self.u is None and name in self.model.input_names:
            hint = " (it is an input: simulate with record_inputs=True)"
        raise KeyError(f"{self.model.name} has no output `{name}`{hint}; its outputs are: {', '.join(self.model.output_names)}")

    def to_pandas(self) -> "pandas.DataFrame":
        """The samples as a ``pandas.DataFrame`` indexed by ``t``: a column per output, then
        the recorded states and inputs (pandas is optional: ``pip install pandas``)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Result.to_pandas() needs pandas: pip install pandas") from None
        columns: Dict[str, npt.NDArray[np.float64]] = {}
        for named in (self.outputs, self.states, self.inputs):
            for name in named:
                columns.setdefault(name, np.asarray(named[name]))
        frame: "pandas.DataFrame" = pd.DataFrame(columns, index=pd.Index(np.asarray(self.t), name="t"))
        return frame

    def plot(self, *names: str, ax: Optional["Axes"] = None) -> "Axes":
        """Plot ``names`` (default: every output) against ``t`` on ``ax`` (a new figure by
        default), labelled by name, and return the axes (matplotlib is optional)."""
        try:
            import matplotlib.pyplot as plt
        except ImportError:
            raise ImportError("Result.plot() needs matplotlib: pip install matplotlib") from None
        if ax is None:
            _, ax = plt.subplots(figsize=(7, 3))
        for name in names or self.model.output_names:
            ax.plot(self.t, self[name], label=name)
        ax.set_xlabel("t (s)")
        ax.set_title(self.model.name)
        ax.legend(loc="best", fontsize="small")
        return ax

    def __repr__(self) -> str:
        return f"<cellarray.Result {self.model.name}: {len(self.t)} samples of {len(self.outputs)} outputs, t = 0…{self.stats['t_end']}>"


def _copy(a: Optional[npt.NDArray[np.float64]]) -> Optional[npt.NDArray[np.float64]]:
    return None if a is None else np.array(a)


class Model:
    """A compiled and stamped model (an array or a system of a ``.cell`` file). Two models
    are equal when they are the same model of the same source text; a model pickles as its
    bundled source (its file, its imports) and its name, and unpickles by compiling that
    once per process."""

    def __init__(self, native: _native.NativeModel, origin: Tuple[str, ...], max_cells: Optional[int] = None) -> None:
        self._native = native
        self._origin = origin
        self._max_cells = max_cells
        self._bundle: Optional[Bundle] = None
        if native.warnings:
            warnings.warn(native.warnings, stacklevel=3)

    # --- pickling and equality
    def bundle(self) -> Bundle:
        """The model's source with every file it imports, as text (what pickling sends):
        packed once, on first use (a model's texts do not change)."""
        if self._bundle is None:
            self._bundle = Bundle.of(self)
        return self._bundle

    def __reduce__(self) -> Tuple[Callable[[Bundle], Model], Tuple[Bundle]]:
        return (_unpickle_model, (self.bundle(),))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Model):
            return NotImplemented
        return self.name == other.name and self.bundle().files == other.bundle().files

    def __hash__(self) -> int:
        return hash((self.name, self.bundle().files))

    # --- names
    @property
    def name(self) -> str:
        return str(self._native.name)

    @property
    def max_cells(self) -> Optional[int]:
        """The expansion limit the model was compiled under (``None``: the default)."""
        return self._max_cells

    @property
    def state_names(self) -> Tuple[str, ...]:
        """The states, in the order of ``x0``, ``Result.x`` and the matrices' rows."""
        return tuple(self._native.states)

    @property
    def input_names(self) -> Tuple[str, ...]:
        """The inputs (the cells' inputs, then the control inputs, one per group)."""
        return tuple(self._native.inputs)

    @property
    def output_names(self) -> Tuple[str, ...]:
        return tuple(self._native.outputs)

    @property
    def control_names(self) -> Tuple[str, ...]:
        """The control inputs (one per group): the last inputs."""
        n = self._native.n_controls
        names = self.input_names
        return names[len(names) - n:] if n else ()

    @property
    def param_names(self) -> Tuple[str, ...]:
        """The tunable params (``simulate(params=…)``)."""
        return tuple(name for name, _ in self._native.params)

    @property
    def states(self) -> List[str]:
        """Deprecated: :attr:`state_names`."""
        deprecated("Model.states", "Model.state_names")
        return list(self.state_names)

    @property
    def inputs(self) -> List[str]:
        """Deprecated: :attr:`input_names`."""
        deprecated("Model.inputs", "Model.input_names")
        return list(self.input_names)

    @property
    def outputs(self) -> List[str]:
        """Deprecated: :attr:`output_names`."""
        deprecated("Model.outputs", "Model.output_names")
        return list(self.output_names)

    @property
    def controls(self) -> List[str]:
        """Deprecated: :attr:`control_names`."""
        deprecated("Model.controls", "Model.control_names")
        return list(self.control_names)

    @property
    def params(self) -> Dict[str, float]:
        """The tunable params and their defaults."""
        return dict(self._native.params)

    @property
    def x0(self) -> npt.NDArray[np.float64]:
        """The initial state."""
        return np.array(self._native.x0)

    @property
    def is_linear(self) -> bool:
        return bool(self._native.is_linear)

    @property
    def files(self) -> List[Tuple[str, str]]:
        """``(path, text)`` of every file the model was read from, its own first."""
        return list(self._native.files)

    def __repr__(self) -> str:
        return f"<cellarray.Model {self.name}: {len(self.state_names)} states, {len(self.input_names)} inputs, {len(self.output_names)} outputs>"

    def svg(self) -> str:
        """The model drawn as ``cellc draw`` draws it, as SVG text."""
        return str(self._native.draw_svg())

    def _repr_html_(self) -> str:
        from ._notebook import model_html

        return model_html(self)

    # --- equations
    def matrices(self) -> Dict[str, "scipy.sparse.csr_array"]:
        """``{"A", "B", "C", "D"}`` as ``scipy.sparse.csr_array``: ``dx = A x + B u (+ the
        nonlinear remainders, not in these)``, ``y = C x + D u``."""
        a, b, c, d = self._native.matrices()
        return {"A": _sparse(a), "B": _sparse(b), "C": _sparse(c), "D": _sparse(d)}

    def linearize(
        self,
        x: Union[Mapping[str, float], npt.ArrayLike, None] = None,
        u: Union[Mapping[str, float], npt.ArrayLike, None] = None,
        t: float = 0.0,
    ) -> Dict[str, Any]:
        """The linearisation at an operating point: ``{"A", "B", "C", "D"}`` (sparse) and
        ``"operating_point"`` ``{"t", "x", "u", "dx", "y"}`` (``t`` a number, the others
        :class:`Named`: by name, or ``np.asarray`` in order). ``x`` defaults to the initial
        state and ``u`` to zeros; each may be an array of every value or a dict of names
        (the rest keep their default)."""
        t = _finite("t", t)
        xv = self._point("state", self.state_names, x, self.x0)
        uv = self._point("input", self.input_names, u, np.zeros(len(self.input_names)))
        r = self._native.linearize(t, xv.tolist(), uv.tolist())
        op = {
            "t": r["t"],
            "x": Named(self.state_names, r["x"], "state"),
            "u": Named(self.input_names, r["u"], "input"),
            "dx": Named(self.state_names, r["dx"], "state"),
            "y": Named(self.output_names, r["y"], "output"),
        }
        return {"A": _sparse(r["A"]), "B": _sparse(r["B"]), "C": _sparse(r["C"]), "D": _sparse(r["D"]), "operating_point": op}

    def _point(self, what: str, names: Sequence[str], v: Any, default: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        out = np.array(default, dtype=float)
        if v is None:
            return out
        if isinstance(v, Mapping):
            for k, val in v.items():
                if k not in names:
                    raise ValueError(f"{self.name} has no {what} `{k}`; its {what}s are: {', '.join(names) or '(none)'}")
                out[list(names).index(k)] = _finite(f"{what} `{k}`", val)
            return out
        arr = np.asarray(v, dtype=float).ravel()
        if arr.shape != out.shape:
            raise ValueError(f"{what}s: expected {len(names)} values (one per {what}), got {arr.size}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{what}s must be finite numbers")
        return arr

    def analyze(self, pmf: Optional[float] = None) -> Dict[str, Any]:
        """The static, stochastic and robustness properties (thesis ch. 5) as the dict of
        ``cellc analyze --format json``: stiffness, max_force, free_displacement, travel,
        mclu, critical_cell (1-based), wfff, sensitivity, broadcast, recruitment… and, with
        ``pmf=p``, the exact probability mass function of the tension."""
        if pmf is not None:
            pmf = _finite("pmf", pmf)
        analysis: Dict[str, Any] = json.loads(self._native.analyze(pmf))
        return analysis

    def trim(
        self,
        hold: Mapping[str, Union[float, str]],
        free: Union[str, Sequence[str]],
        *,
        bounds: Tuple[float, float] = (0.0, 1.0),
        u_des: float = 0.0,
        inputs: Optional[Mapping[str, float]] = None,
        params: Optional[Mapping[str, float]] = None,
    ) -> Dict[str, Any]:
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
        posture: Dict[str, Any] = json.loads(self._native.trim(held, [f.strip() for f in free], (lo, hi), u_des, fixed, ps))
        return posture

    def fit(
        self,
        data: Union[str, "os.PathLike[str]", Mapping[str, npt.ArrayLike]],
        variables: Mapping[str, Union[float, Tuple[float, float, float]]],
        *,
        time: str = "t",
        columns: Optional[Union[Sequence[str], Mapping[str, str]]] = None,
        sigma: Optional[Mapping[str, float]] = None,
        weight: Optional[Mapping[str, float]] = None,
        window: Optional[Tuple[float, float]] = None,
        inputs: Optional[Mapping[str, Union[str, float]]] = None,
        all_inputs: Optional[Union[str, float]] = None,
        params: Optional[Mapping[str, float]] = None,
        method: Optional[str] = None,
        dt: Optional[float] = None,
        rtol: Optional[float] = None,
        atol: Optional[float] = None,
        solver: str = "lm",
        differences: bool = False,
        max_iterations: int = 200,
        x0: Optional[Start] = None,
    ) -> Dict[str, Any]:
        """Fit tunable params and signal placeholders to measurements, as ``cellc fit`` (the
        same library function): ``data`` is a CSV file's path, or a dict of column names to
        arrays (with the time column ``time``); ``variables`` maps each variable (a tunable
        param, or a placeholder ``$name`` written in a signal text of ``inputs`` /
        ``all_inputs``) to its start or ``(start, lo, hi)``. ``columns`` names the measured
        columns (a list, or a dict column → the output or state it measures; default every
        column named like one), ``sigma`` their noise levels (weights 1/σ²; standard errors
        then absolute), ``weight`` relative weights, ``window`` the time span kept. Signals
        are numbers or texts (the CLI's forms). Every run starts from the initial state, or
        from ``x0`` in any form ``simulate`` takes (a dict of states, a trim result, a posture
        file, an array); the start is not fitted. ``solver``: ``"lm"`` (Levenberg–Marquardt,
        Jacobian from forward sensitivities where it can) or ``"nelder-mead"``. Returns the
        dict of ``cellc fit --format json`` (``"variables"`` with ``value``, ``std_error``,
        ``derivatives``; ``"correlations"``, ``"columns"``, ``"warnings"``…). Ctrl-C stops the
        search and returns the best point so far (its ``"end"`` is ``"stopped"``). A bad
        measurement, variable or signal raises ``ValueError`` (an unknown input
        ``KeyError``)."""
        if isinstance(data, (str, os.PathLike)):
            file = os.fspath(data)
            with open(file, encoding="utf-8") as f:
                text = f.read()
        elif isinstance(data, Mapping):
            file, text = "<data>", _csv_text(data)
        else:
            raise TypeError(f"data must be a CSV file's path or a dict of columns, not {type(data).__name__}")
        if not isinstance(variables, Mapping) or not variables:
            raise TypeError("variables must be a non-empty dict of names to a start or (start, lo, hi)")
        vs = [_fit_variable(k, v) for k, v in variables.items()]
        cols = _fit_columns(columns, sigma or {}, weight or {})
        win = None if window is None else (_finite("window[0]", window[0]), _finite("window[1]", window[1]))
        texts: Dict[str, str] = {}
        if all_inputs is not None:
            for name in self.control_names:
                texts[name] = _fit_signal("all_inputs", all_inputs)
        for name, v in (inputs or {}).items():
            _check_str("an input name", name)
            texts[name] = _fit_signal(f"input `{name}`", v)
        ps = [(str(k), _finite(f"param `{k}`", v)) for k, v in (params or {}).items()]
        report: Dict[str, Any] = json.loads(
            self._native.fit(
                text, file, time, cols, win, vs, list(texts.items()), ps, method, dt, rtol, atol,
                solver, bool(differences), int(max_iterations), self._start(x0),
            )
        )
        return report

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
        record_states: bool = False,
        record_inputs: bool = False,
        x0: Optional[Start] = None,
        states: Optional[bool] = None,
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
        keeps every K-th step (K at most the run's number of steps);
        ``record_states=True`` records the states too, ``record_inputs=True`` the inputs'
        values at the samples (``states=True`` is the deprecated spelling of
        ``record_states``).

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
        if states is not None:
            deprecated("simulate(states=…)", "simulate(record_states=…)")
            record_states = states
        t_end, dt, rtol_v, atol_v = _run_args(t_end, dt, method, rtol, atol, every)
        signals = self._signals(inputs, all_inputs)
        ps = []
        for k, v in (params or {}).items():
            _check_str("a param name", k)
            ps.append((k, _finite(f"param `{k}`", v)))
        start = self._start(x0)
        tb, yb, xb, ub, stats, final = self._native.simulate(
            t_end, method, dt, rtol_v, atol_v, int(every), signals, ps, bool(record_states), bool(record_inputs), start
        )
        t = np.frombuffer(tb, dtype=np.float64)
        y = np.frombuffer(yb, dtype=np.float64).reshape(len(t), len(self.output_names))
        x = None if xb is None else np.frombuffer(xb, dtype=np.float64).reshape(len(t), len(self.state_names))
        u = None if ub is None else np.frombuffer(ub, dtype=np.float64).reshape(len(t), len(self.input_names))
        return Result(self, t, y, x, u, stats, final)

    def _start(self, x0: Any) -> Optional[List[Tuple[str, float, bool]]]:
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
                f"{len(self.state_names)} values, not {type(x0).__name__}"
            ) from None
        if arr.ndim != 1 or arr.size != len(self.state_names):
            raise ValueError(f"x0: an array needs one value per state, {len(self.state_names)}, not shape {arr.shape}")
        return [(n, float(v), False) for n, v in zip(self.state_names, arr.tolist())]

    def _signals(self, inputs: Optional[Mapping[str, Input]], all_inputs: Optional[Input]) -> List[Tuple[int, _native.Signal]]:
        specs: Dict[str, _native.Signal] = {}
        if all_inputs is not None:
            if not self.control_names:
                warnings.warn(f"{self.name} has no control inputs; all_inputs drives nothing", stacklevel=3)
            for name in self.control_names:
                specs[name] = _input_spec(name, all_inputs)
        if inputs is not None:
            if not isinstance(inputs, Mapping):
                raise TypeError(f"inputs must be a dict of input names to signals, not {type(inputs).__name__}")
            for name, v in inputs.items():
                _check_str("an input name", name)
                if name not in self.input_names:
                    raise ValueError(f"{self.name} has no input `{name}`; its inputs are: {', '.join(self.input_names) or '(none)'}")
                specs[name] = _input_spec(name, v)
        names = list(self.input_names)
        return [(names.index(name), spec) for name, spec in specs.items()]


def _run_args(t_end: Any, dt: Any, method: Any, rtol: Any, atol: Any, every: Any) -> Tuple[float, Optional[float], Optional[float], Optional[float]]:
    """The integrator settings of a run checked, each error naming its argument and what it
    accepts: ``(t_end, dt, rtol, atol)`` as numbers. Shared by :meth:`Model.simulate` and
    the Dask helpers, which check on the client before submitting anything."""
    t_end = _finite("t_end", t_end)
    if t_end <= 0:
        raise ValueError(f"t_end must be a positive time, not {t_end}")
    if dt is not None:
        dt = _finite("dt", dt)
        if dt <= 0:
            raise ValueError(f"dt must be a positive step, not {dt}")
    if method is not None:
        _check_str("method", method)
        if method not in _native.METHODS:
            raise ValueError(f"method must be one of {', '.join(map(repr, _native.METHODS))}, not {method!r}")
    rtol_v = None if rtol is None else _finite("rtol", rtol)
    atol_v = None if atol is None else _finite("atol", atol)
    if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
        raise ValueError(f"every must be a whole number ≥ 1 (1 keeps every step), not {every!r}")
    steps = math.ceil(t_end / (dt if dt is not None else t_end / 1000) * (1 - 1e-12))
    if every > max(steps, 1):
        raise ValueError(
            f"every must be at most the run's number of steps, {steps} (t_end / dt), not {every}: "
            "larger keeps only the first sample"
        )
    return t_end, dt, rtol_v, atol_v


def _csv_text(data: Mapping[str, npt.ArrayLike]) -> str:
    """A dict of equally long columns as CSV text (repr of each float: exact)."""
    names = [str(k) for k in data]
    cols = [np.asarray(data[k], dtype=float).ravel() for k in data]
    if not cols or any(c.size != cols[0].size for c in cols):
        raise ValueError("data: every column needs as many values as the others")
    lines = [",".join(names)]
    lines += [",".join(repr(float(c[i])) for c in cols) for i in range(cols[0].size)]
    return "\n".join(lines) + "\n"


def _fit_variable(name: str, v: Any) -> Tuple[str, float, float, float]:
    """A fit variable ``(name, start, lo, hi)`` (no bounds: ±inf)."""
    _check_str("a variable name", name)
    if isinstance(v, (tuple, list)):
        if len(v) != 3:
            raise ValueError(f"variable `{name}`: give a start or (start, lo, hi), not {v!r}")
        lo = -math.inf if v[1] is None else float(v[1])
        hi = math.inf if v[2] is None else float(v[2])
        return (name.lstrip("$"), _finite(f"variable `{name}`", v[0]), lo, hi)
    return (name.lstrip("$"), _finite(f"variable `{name}`", v), -math.inf, math.inf)


def _fit_columns(
    columns: Optional[Union[Sequence[str], Mapping[str, str]]], sigma: Mapping[str, float], weight: Mapping[str, float]
) -> List[Tuple[str, Optional[str], Optional[float], Optional[float]]]:
    """The measured columns ``(column, target, sigma, weight)`` the native fit takes."""
    if columns is None:
        named: Dict[str, Optional[str]] = {k: None for k in list(sigma) + list(weight)}
    elif isinstance(columns, Mapping):
        named = {str(k): str(v) for k, v in columns.items()}
    elif isinstance(columns, str):
        named = {columns: None}
    else:
        named = {str(k): None for k in columns}
    for k in list(sigma) + list(weight):
        if k not in named:
            raise ValueError(f"sigma/weight `{k}` is not a measured column; name it in columns")
    return [
        (k, t, None if k not in sigma else float(sigma[k]), None if k not in weight else float(weight[k]))
        for k, t in named.items()
    ]


def _fit_signal(what: str, v: Any) -> str:
    """A fit's signal as text: a number or a signal text (placeholders ``$name`` allowed)."""
    if isinstance(v, str):
        return v
    if isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool):
        return repr(_finite(what, v))
    raise TypeError(f"{what}: a fit's signal is a number or a signal text such as 'step($t_on, 1)', not {type(v).__name__}")


def _start_value(name: str, v: Any, what: str = "x0") -> Tuple[str, float, bool]:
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


def _input_spec(name: str, v: Any) -> _native.Signal:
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
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise TypeError(f"{what} must be a whole number (an index into the list), not {type(v).__name__}")
    if v < 0:
        raise ValueError(f"{what} must be an index ≥ 0 into the list of topologies, not {v!r}")
    return str(int(v))


def _cells(n: Any) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise TypeError(f"n (the number of cells) must be a whole number, not {type(n).__name__}")
    if not 1 <= n <= _native.MAX_CELLS:
        raise ValueError(f"n (the number of cells) must be 1 to {_native.MAX_CELLS}, not {n!r}")
    return int(n)


def count_topologies(n: int) -> int:
    """How many topologies (fingerprints) there are with ``n`` cells (combinatorial, instant)."""
    return int(_native.count_topologies(_cells(n)))


def topologies(n: int, start: Optional[int] = 0, end: Optional[int] = None) -> Iterator[str]:
    """The fingerprints of ``n`` cells in the deterministic order of ``cellc enumerate``,
    from index ``start`` (``None``: 0) to ``end`` (default: the last), one at a time."""
    return _native.topologies(_cells(n), _index("start", start) or "0", _index("end", end))


def topology_table(
    n: int,
    *,
    cell: str = "Spring",
    cells: Union[str, "os.PathLike[str]", None] = None,
    mass: float = 1.0,
    start: Optional[int] = 0,
    end: Optional[int] = None,
    near: Union[str, "Model", None] = None,
) -> npt.NDArray[np.void]:
    """The static properties of every topology with ``n`` cells (``cellc enumerate N
    --analyze``), in parallel, as a NumPy structured array in list order: ``fingerprint``
    and the :data:`TOPOLOGY_COLUMNS`. ``cell`` is the cell at every position (``"Spring"``,
    the forced unit spring of the thesis's Fig. 33, or e.g. ``"Hill(k = 2)"``); ``cells`` a
    ``.cell`` file (or text) with the cell types it may name. With ``near`` (a fingerprint
    or an array :class:`Model`, ``n`` at most 16) a last column ``distance`` holds each
    topology's similarity distance to it (``cellc enumerate N --analyze --near A``; filter
    ``table[table["distance"] <= d]`` for ``--within d``). Topologies that cannot be
    analysed are left out (``table.dtype.metadata["failed"]`` counts them)."""
    _check_str("cell", cell)
    target = None if near is None else _topology_arg("near", near)
    return _table(_cells(n), cell, _cell_source(cells), _finite("mass", mass), _index("start", start), _index("end", end), target)


def _cell_source(cells: Union[str, "os.PathLike[str]", None]) -> Optional[Tuple[str, str]]:
    if cells is None:
        return None
    if isinstance(cells, os.PathLike) or (isinstance(cells, str) and "{" not in cells):
        path = os.fspath(cells)
        with open(path, encoding="utf-8") as f:
            return (path, f.read())
    _check_str("cells", cells)
    return ("<cells>", cells)


def _table(
    n: int, cell: str, cells: Optional[Tuple[str, str]], mass: float, start: Optional[str], end: Optional[str],
    near: Union[str, _native.NativeModel, None] = None,
) -> npt.NDArray[np.void]:
    fps, values, failed = _native.topology_table(n, start or "0", end, cell, cells, mass, near)
    columns = TOPOLOGY_COLUMNS + (() if near is None else ("distance",))
    width = max((len(f) for f in fps), default=1)
    dtype = np.dtype([("fingerprint", f"U{width}")] + [(c, "f8") for c in columns], metadata={"failed": failed})
    table = np.empty(len(fps), dtype=dtype)
    table["fingerprint"] = fps
    v = np.frombuffer(values, dtype=np.float64).reshape(len(fps), len(columns))
    for k, c in enumerate(columns):
        table[c] = v[:, k]
    return table


def _topology_arg(what: str, v: Any) -> Union[str, _native.NativeModel]:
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


def similarity(a: Union[str, Model], b: Union[str, Model]) -> Dict[str, Any]:
    """The thesis's similarity distance of two arrays (fingerprints or array models
    of one cell type), as ``cellc similarity --format json`` gives it: ``distance``, ``root``
    (the best common root's fingerprint) and, for ``a`` and ``b``, ``root_cells``, ``grown``
    and ``steps`` (from the root to the array, in words). Identical arrays are at 0, mirror
    images at 1; each array has at most 16 cells."""
    result: Dict[str, Any] = json.loads(_native.similarity(_topology_arg("a", a), _topology_arg("b", b)))
    return result


# --- morphological computation

#: One run for :func:`mc`: ``(world, action)``, each samples × columns (or 1-D for one column).
Run = Tuple[npt.ArrayLike, npt.ArrayLike]


def _columns(what: str, run: int, a: npt.ArrayLike) -> List[List[float]]:
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ValueError(f"run {run + 1}: {what} must be a 1-D array or a 2-D array (samples × columns), not {arr.ndim}-D")
    return [np.ascontiguousarray(arr[:, k]).tolist() for k in range(arr.shape[1])]


def mc(runs: Union[Run, Sequence[Run]], *, lag: int = 1, estimator: str = "binning", bins: int = 8, k: int = 4) -> Dict[str, Any]:
    """Morphological computation (the Haeufle et al. supplement's eqs 1–7) from runs of
    ``(world, action)``, each an array of samples × columns (or 1-D for one column); pairs
    (W, W') are formed inside each run, ``lag`` samples apart. ``estimator``: ``"binning"``
    (``bins`` per column) or ``"knn"`` (``k`` neighbours). Returns mc_w_bits,
    mc_w_normalised, mc_a_bits, mc_a_normalised, world_states, samples (and occupancy for
    binning)."""
    if isinstance(runs, tuple) and len(runs) == 2 and not isinstance(runs[0], tuple):
        pairs: Sequence[Run] = [runs]
    else:
        pairs = cast("Sequence[Run]", runs)
    _mc_args(lag, estimator, bins, k)
    cols = [(_columns("world", i, w), _columns("action", i, a)) for i, (w, a) in enumerate(pairs)]
    return dict(_native.mc(cols, int(lag), estimator, int(bins), int(k)))


def _mc_args(lag: Any, estimator: Any, bins: Any, k: Any) -> None:
    """The estimator's settings checked, each error naming its argument and its range."""
    _check_str("estimator", estimator)
    if estimator not in ("binning", "knn"):
        raise ValueError(f"estimator must be 'binning' or 'knn', not {estimator!r}")
    for name, v, low in (("lag", lag, 1), ("bins", bins, 2), ("k", k, 1)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise TypeError(f"{name} must be a whole number, not {type(v).__name__}")
        if not low <= v <= 2**31:
            raise ValueError(f"{name} must be a whole number from {low} to 2**31, not {v!r}")


def _unpickle_model(bundle: Bundle) -> Model:
    """A pickled :class:`Model` back: its bundle compiled in this process (once per bundle)."""
    model, _ = bundle.open()
    return model
