"""Presets: the thesis' parameter sets as model files shipped with the package.

Each preset is ``creepgroan/presets/<name>.toml``, a model file (see
:mod:`creepgroan.io.model_file`) whose comments give the thesis source of every
value and the justification of every value the thesis does not give.
"""

from __future__ import annotations

import difflib
import os
import tomllib
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from creepgroan.errors import ParameterError

if TYPE_CHECKING:
    from creepgroan.models import BrakeModel

__all__ = ["list_presets", "load_preset", "preset_summary", "preset_text", "resolve_model"]

_SUFFIX = ".toml"


def _directory():
    return resources.files("creepgroan") / "presets"


def list_presets() -> list[str]:
    """Names of the shipped presets, sorted.

    Returns
    -------
    list of str
    """
    return sorted(
        entry.name[: -len(_SUFFIX)]
        for entry in _directory().iterdir()
        if entry.name.endswith(_SUFFIX) and entry.is_file()
    )


def _unknown(name: str) -> ParameterError:
    names = list_presets()
    match = difflib.get_close_matches(name, names, n=1)
    hint = f'; did you mean "{match[0]}"?' if match else ""
    return ParameterError(
        name,
        f"unknown preset{hint} (available: {', '.join(names)}; "
        "or give the path of a model .toml file)",
    )


def preset_text(name: str) -> str:
    """The TOML text of a preset, comments included.

    Parameters
    ----------
    name : str
        A name from :func:`list_presets`.

    Returns
    -------
    str

    Raises
    ------
    ParameterError
        Unknown preset (the message lists the available ones).
    """
    if name not in list_presets():
        raise _unknown(name)
    return (_directory() / f"{name}{_SUFFIX}").read_text(encoding="utf-8")


def preset_summary(name: str) -> dict[str, str]:
    """Model type, friction law and title of a preset, without building the model.

    Parameters
    ----------
    name : str

    Returns
    -------
    dict
        Keys ``name``, ``type``, ``friction``, ``title`` (``""`` where absent).
    """
    tree = tomllib.loads(preset_text(name))
    model = tree.get("model", {})
    meta = tree.get("meta", {})
    return {
        "name": name,
        "type": str(model.get("type", "")),
        "friction": str(model.get("friction", "")),
        "title": str(meta.get("title", "")),
    }


def load_preset(name: str, overrides: Sequence[str] = ()) -> BrakeModel:
    """Build the brake model of a preset.

    Parameters
    ----------
    name : str
        A name from :func:`list_presets`; it becomes the model's name.
    overrides : sequence of str
        ``section.key=value`` items (the CLI's ``--set``), e.g. ``model.type=one-dof``.

    Returns
    -------
    BrakeModel

    Raises
    ------
    ParameterError
        Unknown preset, or an override that makes the model invalid.
    """
    # Building a model needs numpy and the model layers; listing and printing presets
    # (`creepgroan presets`, a start-up budget of 0.4 s) does not: imported here.
    from creepgroan.io.model_file import loads_model

    return loads_model(preset_text(name), name, overrides, source=f"preset {name}")


def resolve_model(name_or_path: str | Path, overrides: Sequence[str] = ()) -> BrakeModel:
    """A preset by name, or a model file by path.

    A string that is a preset name is a preset; otherwise a string that ends in
    ``.toml``, contains a path separator or names an existing file is a path;
    anything else is an unknown preset.

    Parameters
    ----------
    name_or_path : str or Path
        A preset name (``"idealized-brake"``) or a path to a TOML model file.
    overrides : sequence of str
        ``section.key=value`` items applied before building.

    Returns
    -------
    BrakeModel

    Raises
    ------
    ParameterError
        Unknown preset (with a did-you-mean and the list), unreadable or invalid file.
    """
    from creepgroan.io.model_file import load_model

    if isinstance(name_or_path, Path):
        return load_model(name_or_path, overrides=overrides)
    text = str(name_or_path)
    if text in list_presets():
        return load_preset(text, overrides)
    seps = {os.sep, "/"} | ({os.altsep} if os.altsep else set())
    if text.endswith(_SUFFIX) or any(s in text for s in seps) or Path(text).is_file():
        return load_model(text, overrides=overrides)
    raise _unknown(text)
