"""A dataset as plain parts: named variables (dims, numpy data, attributes), coordinates,
global attributes; the neutral description between a result and its files.

A result that has to be written quickly (``creepgroan simulate --out x.nc``) is built as a
:class:`DatasetDescription` and written by :func:`creepgroan.io.netcdf.write_netcdf` through
h5netcdf directly: building an ``xarray.Dataset`` imports xarray and pandas, which take
longer than the simulation they would hold. :meth:`DatasetDescription.to_xarray` makes the
Dataset of the API from the same parts, and :meth:`DatasetDescription.from_xarray` takes a
Dataset apart, so that every result goes through one writer.

The description is a container, not an array library: it knows names, dimensions, sizes
and attributes; arithmetic and selection belong to xarray.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["DatasetDescription", "Variable"]


@dataclass
class Variable:
    """One variable: its dimension names, its values, its attributes and its file encoding
    (``encoding`` as xarray keeps it: what a file it was read from said, e.g. chunk sizes)."""

    dims: tuple[str, ...]
    data: np.ndarray
    attrs: dict[str, Any] = field(default_factory=dict)
    encoding: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.dims = (self.dims,) if isinstance(self.dims, str) else tuple(self.dims)
        self.data = np.asarray(self.data)
        if self.data.ndim != len(self.dims):
            raise ValueError(
                f"{len(self.dims)} dimension names {self.dims} for data of shape {self.data.shape}"
            )

    @property
    def values(self) -> np.ndarray:
        return self.data

    @property
    def dtype(self) -> np.dtype:
        return self.data.dtype

    @property
    def shape(self) -> tuple[int, ...]:
        return self.data.shape

    @property
    def ndim(self) -> int:
        return self.data.ndim

    @property
    def size(self) -> int:
        return self.data.size

    def copy(self) -> Variable:
        """A copy with its own attribute and encoding dicts (the data is shared)."""
        return Variable(self.dims, self.data, dict(self.attrs), dict(self.encoding))


@dataclass
class DatasetDescription:
    """Variables in order, which of them are coordinates, and the global attributes.

    Parameters
    ----------
    variables : dict of str to Variable
        Every variable, coordinates included, in the order they are written.
    coord_names : iterable of str
        The names among ``variables`` that are coordinates (a variable named like its one
        dimension is a dimension coordinate).
    attrs : dict
        Global attributes.
    encoding : dict
        Dataset-level encoding as xarray keeps it (e.g. ``unlimited_dims``).
    """

    variables: dict[str, Variable]
    coord_names: set[str] = field(default_factory=set)
    attrs: dict[str, Any] = field(default_factory=dict)
    encoding: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.variables = dict(self.variables)
        self.coord_names = set(self.coord_names)
        unknown = self.coord_names - set(self.variables)
        if unknown:
            raise ValueError(f"coordinates without a variable: {sorted(unknown)}")
        self.sizes  # noqa: B018 - checks that the dimensions agree

    @classmethod
    def build(
        cls,
        data_vars: Mapping[str, Variable],
        coords: Mapping[str, Variable] = (),
        attrs: Mapping[str, Any] = (),
    ) -> DatasetDescription:
        """From data variables and coordinates (written in that order)."""
        coords = dict(coords)
        return cls({**dict(data_vars), **coords}, set(coords), dict(attrs))

    # -- reading ---------------------------------------------------------------------------

    @property
    def sizes(self) -> dict[str, int]:
        """Dimension name -> length, in order of first use."""
        sizes: dict[str, int] = {}
        for name, var in self.variables.items():
            for dim, n in zip(var.dims, var.shape, strict=True):
                if sizes.setdefault(dim, n) != n:
                    raise ValueError(
                        f"dimension {dim!r} has length {sizes[dim]} and {n} (variable {name!r})"
                    )
        return sizes

    @property
    def data_vars(self) -> dict[str, Variable]:
        return {k: v for k, v in self.variables.items() if k not in self.coord_names}

    @property
    def coords(self) -> dict[str, Variable]:
        return {k: v for k, v in self.variables.items() if k in self.coord_names}

    def __contains__(self, name: object) -> bool:
        return name in self.variables

    def __getitem__(self, name: str) -> Variable:
        return self.variables[name]

    def copy(self) -> DatasetDescription:
        """A copy whose dicts (of variables and of attributes) are its own; data shared."""
        return DatasetDescription(
            {k: v.copy() for k, v in self.variables.items()},
            set(self.coord_names),
            dict(self.attrs),
            dict(self.encoding),
        )

    def set_coords(self, names: Iterable[str]) -> None:
        """Make the variables ``names`` coordinates (in place)."""
        names = set(names)
        missing = names - set(self.variables)
        if missing:
            raise KeyError(f"no variables {sorted(missing)}")
        self.coord_names |= names

    # -- xarray ----------------------------------------------------------------------------

    @classmethod
    def from_xarray(cls, ds: xr.Dataset) -> DatasetDescription:
        """The parts of an ``xarray.Dataset`` (values loaded, not copied where in memory)."""
        return cls(
            {
                str(name): Variable(
                    tuple(map(str, var.dims)), var.values, dict(var.attrs), dict(var.encoding)
                )
                for name, var in ds.variables.items()
            },
            {str(name) for name in ds.coords},
            dict(ds.attrs),
            dict(ds.encoding),
        )

    def to_xarray(self) -> xr.Dataset:
        """The ``xarray.Dataset`` of these parts (data shared, not copied)."""
        import xarray as xr

        def variable(var: Variable):
            out = xr.Variable(var.dims, var.data, dict(var.attrs))
            out.encoding = dict(var.encoding)
            return out

        # all in one mapping, then marked: the variables keep their order
        ds = xr.Dataset({k: variable(v) for k, v in self.variables.items()}, attrs=dict(self.attrs))
        ds = ds.set_coords(
            [k for k in self.variables if k in self.coord_names and k in ds.data_vars]
        )
        ds.encoding = dict(self.encoding)
        return ds
