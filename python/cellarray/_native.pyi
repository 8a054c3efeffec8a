"""Types of the native half (`python/src/lib.rs`, built by maturin): what the Python half
calls. Not public API: use the functions and classes of :mod:`cellarray`."""

import os
from typing import Any, Callable, Dict, Iterator, List, Literal, Optional, Sequence, Tuple, Union

__version__: str
MAX_CELLS: int
METHODS: List[str]

class CompileError(ValueError):
    # raised with `(severity, code, message, file, line, column, notes)` tuples; the Python
    # half replaces them with `cellarray.Diagnostic`s before they reach the user
    diagnostics: List[Any]

class TrimInfeasible(ValueError): ...
class LimitWarning(UserWarning): ...
class SimulationError(RuntimeError): ...

_Path = Union[str, "os.PathLike[str]"]
#: A sparse matrix as `(rows, cols, i, j, v)`.
Triplets = Tuple[int, int, List[int], List[int], List[float]]
#: One input's source in the tagged form `source` (lib.rs) reads.
Signal = Union[
    Tuple[Literal["const"], float],
    Tuple[Literal["text"], str],
    Tuple[Literal["table"], List[float], List[float]],
    Tuple[Literal["call"], Callable[[float], float]],
]

class NativeModel:
    name: str
    states: List[str]
    inputs: List[str]
    outputs: List[str]
    params: List[Tuple[str, float]]
    n_controls: int
    x0: List[float]
    is_linear: bool
    delays: List[float]
    files: List[Tuple[str, str]]
    warnings: str
    def matrices(self) -> Tuple[Triplets, Triplets, Triplets, Triplets]: ...
    def simulate(
        self,
        t_end: float,
        method: Optional[str],
        dt: Optional[float],
        rtol: Optional[float],
        atol: Optional[float],
        every: int,
        signals: List[Tuple[int, Signal]],
        params: List[Tuple[str, float]],
        record_states: bool,
        record_inputs: bool,
        x0: Optional[List[Tuple[str, float, bool]]],
    ) -> Tuple[bytes, bytes, Optional[bytes], Optional[bytes], Dict[str, Any], List[float]]: ...
    def linearize(self, t: float, x: Optional[List[float]], u: List[float]) -> Dict[str, Any]: ...
    def trim(
        self,
        hold: List[Tuple[str, float, bool]],
        free: List[str],
        bounds: Tuple[float, float],
        u_des: float,
        inputs: List[Tuple[str, float]],
        params: List[Tuple[str, float]],
    ) -> str: ...
    def fit(
        self,
        data: str,
        file: str,
        time: str,
        columns: List[Tuple[str, Optional[str], Optional[float], Optional[float]]],
        window: Optional[Tuple[float, float]],
        variables: List[Tuple[str, float, float, float]],
        signals: List[Tuple[str, str]],
        params: List[Tuple[str, float]],
        method: Optional[str],
        dt: Optional[float],
        rtol: Optional[float],
        atol: Optional[float],
        solver: str,
        differences: bool,
        max_iterations: int,
        x0: Optional[List[Tuple[str, float, bool]]] = None,
    ) -> str: ...
    def analyze(self, pmf: Optional[float]) -> str: ...
    def draw_svg(self) -> str: ...
    def topology(self) -> str: ...

class Topologies(Iterator[str]):
    def __iter__(self) -> "Topologies": ...
    def __next__(self) -> str: ...

def load(path: _Path, model: Optional[str] = None, max_cells: Optional[int] = None) -> NativeModel: ...
def loads(text: str, model: Optional[str], name: str, dir: _Path, max_cells: Optional[int] = None) -> NativeModel: ...
def same(a: Union[str, NativeModel], b: Union[str, NativeModel]) -> str: ...
def mirror(a: Union[str, NativeModel]) -> Optional[str]: ...
def similarity(a: Union[str, NativeModel], b: Union[str, NativeModel]) -> str: ...
def count_topologies(n: int) -> str: ...
def topologies(n: int, start: str, end: Optional[str]) -> Topologies: ...
def topology_table(
    n: int, start: str, end: Optional[str], cell: str, cells: Optional[Tuple[str, str]], mass: float,
    near: Union[str, NativeModel, None] = None,
) -> Tuple[List[str], bytes, int]: ...
def topology_columns() -> List[str]: ...
def mc(runs: Sequence[Tuple[Sequence[Sequence[float]], Sequence[Sequence[float]]]], lag: int, estimator: str, bins: int, k: int) -> Dict[str, Any]: ...
def read_posture(path: _Path) -> Tuple[Optional[str], Optional[float], List[Tuple[str, float]], List[Tuple[str, float]]]: ...
