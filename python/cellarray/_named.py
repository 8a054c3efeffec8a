"""Values by name: the one mapping type of the package.

Every place that gives several values with names — a result's outputs, states and inputs, an
operating point's states, inputs, derivatives and outputs — gives a :class:`Named`: a
read-only mapping from each name to its value (a number, or a column of samples) that is
also one NumPy array in name order (``np.asarray(named)``). Lists of names are ``*_names``
tuples (``Model.state_names``)."""

from __future__ import annotations

import warnings
from typing import Any, Iterator, Mapping, Optional, Sequence, Tuple, Type, Union, cast

import numpy as np
import numpy.typing as npt

Key = Union[str, int]


class Named(Mapping[str, Any], np.lib.mixins.NDArrayOperatorsMixin):
    """A read-only mapping ``name → value`` over one array whose last axis runs over the
    names: 1-D (one number per name) or 2-D (samples × names, each value a column).
    ``np.asarray(n)`` is that array; ``n.names`` the names in order. Arithmetic and NumPy
    functions act on the array (``op["dx"] - other["dx"]`` is an ``ndarray``); iteration
    and ``len`` are the mapping's (the names)."""

    __slots__ = ("_names", "_array", "_index", "_what")

    def __init__(self, names: Sequence[str], array: npt.ArrayLike, what: str = "name") -> None:
        arr = np.asarray(array, dtype=float)
        if arr.shape[-1:] != (len(names),):
            raise ValueError(f"{len(names)} names for an array of shape {arr.shape}")
        self._names = tuple(names)
        self._array = arr
        self._index = {n: k for k, n in enumerate(self._names)}
        self._what = what

    @property
    def names(self) -> Tuple[str, ...]:
        """The names, in the order of the array's last axis."""
        return self._names

    def __getitem__(self, key: Key) -> Any:
        if isinstance(key, (int, np.integer)) and not isinstance(key, bool):
            warnings.warn(
                f"indexing by position is deprecated: index by name ({', '.join(self._names[:3])}…) or "
                "use np.asarray(…)[k]",
                DeprecationWarning,
                stacklevel=2,
            )
            return self._array[int(key)] if self._array.ndim == 1 else self._array[..., int(key)]
        # a str, or a bool (an int, but no position): the name lookup misses it
        k = self._index.get(cast(str, key))
        if k is None:
            raise KeyError(f"no {self._what} `{key}`; the {self._what}s are: {', '.join(self._names) or '(none)'}")
        # a number (np.float64) of a 1-D mapping, a column of a 2-D one
        return self._array[k] if self._array.ndim == 1 else self._array[..., k]

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    def __array__(self, dtype: Optional[npt.DTypeLike] = None, copy: Optional[bool] = None) -> npt.NDArray[Any]:
        return self._array if dtype is None else self._array.astype(dtype)

    def __array_ufunc__(self, ufunc: Any, method: str, *inputs: Any, **kwargs: Any) -> Any:
        args = [np.asarray(a) if isinstance(a, Named) else a for a in inputs]
        return getattr(ufunc, method)(*args, **kwargs)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Named):
            return self._names == other._names and np.array_equal(self._array, other._array)
        return Mapping.__eq__(self, other)

    __hash__ = None  # type: ignore[assignment]  # unhashable, as a Mapping: typeshed types object.__hash__ as a method

    def __repr__(self) -> str:
        if self._array.ndim == 1:
            inner = ", ".join(f"{n!r}: {float(v):.6g}" for n, v in zip(self._names, self._array))
            return f"Named({{{inner}}})"
        return f"Named({list(self._names)!r}, {self._array.shape[0]} samples)"

    def __reduce__(self) -> Tuple[Type[Named], Tuple[Tuple[str, ...], npt.NDArray[np.float64], str]]:
        return (Named, (self._names, np.array(self._array), self._what))


def deprecated(old: str, new: str) -> None:
    """Warn that ``old`` is a deprecated spelling of ``new`` (kept for one release)."""
    warnings.warn(f"{old} is deprecated and will be removed in the next release: use {new}", DeprecationWarning, stacklevel=3)
