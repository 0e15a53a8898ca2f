"""The pyuff calls whose names changed: newer pyuff (2.8) calls a file's records
"datasets" and deprecates the older "sets" names (``read_sets``, ``write_sets``,
``get_set_types``) that pyuff 2.5 alone has. Each function uses the name the installed
pyuff offers, so that neither version warns."""

from __future__ import annotations


def dataset_types(uff) -> list:
    """The dataset numbers of the records in the file (58 for a function at nodal DOF)."""
    get = getattr(uff, "get_dataset_types", None) or uff.get_set_types
    return get()


def read_datasets(uff, index=None):
    """The records at ``index`` (all of them when None): a dict for one, else a list."""
    read = getattr(uff, "read_datasets", None)
    return uff.read_sets(index) if read is None else read(index=index)


def write_datasets(uff, datasets, mode: str = "add") -> None:
    """Write the records (``mode``: ``"add"``, ``"overwrite"``)."""
    write = getattr(uff, "write_datasets", None) or uff.write_sets
    write(datasets, mode=mode)
