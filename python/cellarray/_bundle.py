"""A model and everything it reads, packed as text (:class:`Bundle`): how a model travels to
another process — pickled, sent to a ``multiprocessing`` worker or a Dask task — and is
compiled there once per process (cached by content)."""

from __future__ import annotations

import hashlib
import itertools
import os
import re
import tempfile
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple

if TYPE_CHECKING:
    from . import Model

# data files named by signals: table(path[, column]) and steps(path[, column])
_DATA = re.compile(r"\b(table|steps)\(\s*([^,)]+?)\s*(?=[,)])")


@dataclass(frozen=True)
class Bundle:
    """A model and everything it reads, as text: ``files`` maps paths relative to a common
    root to their text, ``main`` is the model's own file among them, ``model`` the array or
    system to stamp; ``data`` maps the data files of signals (their paths as given on the
    client) to ``(name in the bundle, text)``; ``max_cells`` is the expansion limit the model
    was compiled under (``None``: the default), used again where it is opened."""

    files: Tuple[Tuple[str, str], ...]
    main: str
    model: str
    data: Tuple[Tuple[str, Tuple[str, str]], ...] = field(default=())
    max_cells: Optional[int] = None

    @staticmethod
    def of(model: "Model", signals: Sequence[str] = ()) -> "Bundle":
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
        data: List[Tuple[str, Tuple[str, str]]] = []
        for text in signals:
            for m in _DATA.finditer(text):
                path = m.group(2)
                if path not in dict(data):
                    with open(path, encoding="utf-8") as f:
                        data.append((path, (f"data/{len(data)}_{os.path.basename(path)}", f.read())))
        return Bundle(tuple(packed), packed[0][0], model.name, tuple(data), model.max_cells)

    def key(self) -> str:
        h = hashlib.sha256()
        for part in (self.model, self.main, *itertools.chain.from_iterable(self.files)):
            h.update(part.encode())
            h.update(b"\0")
        for path, (name, text) in self.data:
            h.update(f"{path}\0{name}\0{text}\0".encode())
        h.update(f"max_cells\0{self.max_cells}".encode())
        return h.hexdigest()

    def open(self) -> Tuple["Model", str]:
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
            from . import load

            _CACHE[key] = (load(os.path.join(folder, self.main), self.model, max_cells=self.max_cells), folder)
        return _CACHE[key]

    def signal(self, text: str, folder: str) -> str:
        """A signal text with its data files' paths pointing into the worker's copy."""
        names = dict(self.data)

        def swap(m: "re.Match[str]") -> str:
            name = names.get(m.group(2))
            return m.group(0) if name is None else f"{m.group(1)}({os.path.join(folder, name[0])}"

        return _DATA.sub(swap, text)

    def inputs(self, inputs: Optional[Mapping[str, Any]], all_inputs: Any, folder: str) -> Tuple[Optional[Dict[str, Any]], Any]:
        """``inputs`` and ``all_inputs`` with every signal text's data files in the worker's
        copy (:meth:`signal`)."""
        local: Callable[[Any], Any] = lambda v: self.signal(v, folder) if isinstance(v, str) else v
        return (None if inputs is None else {k: local(v) for k, v in inputs.items()}), local(all_inputs)


# per worker process: compiled bundles, and how often each was compiled (for tests)
_CACHE: Dict[str, Tuple["Model", str]] = {}
_COMPILES: Dict[str, int] = {}


def compiles() -> Dict[str, int]:
    """How many times this process compiled each bundle (run it on the workers with
    ``client.run(cellarray.dask.compiles)``)."""
    return dict(_COMPILES)
