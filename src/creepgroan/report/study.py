"""The study file: what a report computes (``docs/report.md``).

A study is a TOML file naming one model, the grid of its map, operating points of
interest, the measured critical points and optional bifurcation, variant, FRF,
identification and continuation requests. Paths in it are relative to the study file.
Every value is checked here, before any computation, and a bad one raises
:class:`~creepgroan.errors.ParameterError` located as ``STUDY.toml: [section] key``.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from creepgroan.errors import ParameterError

__all__ = [
    "BifurcationRequest",
    "MapRequest",
    "OperatingPoint",
    "Study",
    "Variant",
    "load_study",
    "loads_study",
]

#: The tables of a study file and the keys each may hold.
SECTIONS: dict[str, tuple[str, ...]] = {
    "study": ("title", "description"),
    "model": ("file", "set"),
    "map": ("speed", "pressure", "normal_force", "exhaustive", "tile_lines"),
    "measured": ("points",),
    "variants": ("label", "set"),
    "points": ("label", "speed", "pressure", "normal_force", "duration", "sample_rate"),
    "bifurcation": ("label", "sweep", "values", "speed", "pressure", "normal_force"),
    "frf": ("file", "modes", "band", "index"),
    "identification": (
        "record",
        "model",
        "label",
        "recording",
        "channels",
        "method",
        "seed",
        "window",
        "max_evaluations",
        "workers",
        "set",
    ),
    "continuation": None,  # passed to creepgroan.analysis.continuation as it is
}
_ARRAYS = ("variants", "points", "bifurcation")


@dataclass(frozen=True)
class MapRequest:
    """The map grid: ``(start, stop, count)`` of speed [rad/s] and load [bar or N]."""

    speed: tuple[float, float, int]
    load: tuple[float, float, int]
    load_kind: str = "pressure"
    exhaustive: bool = False
    tile_lines: int = 4


@dataclass(frozen=True)
class Variant:
    """One more map of the study's model with ``set`` overrides (e.g. more shaft damping)."""

    label: str
    overrides: tuple[str, ...]


@dataclass(frozen=True)
class OperatingPoint:
    """A marked point: time history, phase portrait and spectrum are shown there."""

    label: str
    speed: float
    load: float
    load_kind: str = "pressure"
    duration: float = 1.0
    sample_rate: float = 5000.0


@dataclass(frozen=True)
class BifurcationRequest:
    """A bifurcation diagram along ``sweep`` (speed or a load) at one held value."""

    label: str
    sweep: str
    values: tuple[float, float, int]
    held: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Study:
    """A parsed study file (see the module docstring)."""

    path: Path
    text: str
    title: str
    description: str
    model: str
    overrides: tuple[str, ...]
    map: MapRequest | None
    measured: Path | None
    variants: tuple[Variant, ...]
    points: tuple[OperatingPoint, ...]
    bifurcations: tuple[BifurcationRequest, ...]
    frf: dict[str, Any] | None
    identification: dict[str, Any] | None
    continuation: dict[str, Any] | None


def _where(path: str, section: str, key: str | None = None, index: int | None = None) -> str:
    head = f"[[{section}]] {index + 1}" if index is not None else f"[{section}]"
    return f"{path}: {head}" + (f" {key}" if key else "")


def _number(where: str, value: Any, *, positive: bool = False, nonnegative: bool = False):
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(where, f"expected a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ParameterError(where, f"must be finite, got {value!r}")
    if positive and x <= 0:
        raise ParameterError(where, f"must be > 0, got {value!r}")
    if nonnegative and x < 0:
        raise ParameterError(where, f"must be >= 0, got {value!r}")
    return x


def _range(where: str, value: Any, *, positive: bool = False) -> tuple[float, float, int]:
    """``[start, stop, count]``: count points from start to stop inclusive."""
    if not isinstance(value, list) or len(value) != 3:
        raise ParameterError(where, f"expected [start, stop, count], got {value!r}")
    a = _number(where, value[0], positive=positive, nonnegative=True)
    b = _number(where, value[1], positive=positive, nonnegative=True)
    n = value[2]
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise ParameterError(where, f"count must be an integer >= 2, got {n!r}")
    if not b > a:
        raise ParameterError(where, f"needs stop > start, got {value!r}")
    return a, b, n


def _overrides(where: str, value: Any) -> tuple[str, ...]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(v, str) and "=" in v for v in value):
        raise ParameterError(
            where, f"expected a list of 'section.key=value' strings, got {value!r}"
        )
    return tuple(value)


def _text(where: str, value: Any) -> str:
    if not isinstance(value, str):
        raise ParameterError(where, f"expected a string, got {value!r}")
    return value


def _load(where_of, body: dict, *, required: bool) -> tuple[str, float] | None:
    kinds = [k for k in ("pressure", "normal_force") if k in body]
    if len(kinds) > 1:
        raise ParameterError(where_of(None), "give pressure [bar] or normal_force [N], not both")
    if not kinds:
        if required:
            raise ParameterError(where_of(None), "needs pressure [bar] or normal_force [N]")
        return None
    return kinds[0], _number(where_of(kinds[0]), body[kinds[0]], nonnegative=True)


def _file(base: Path, where: str, value: Any) -> Path:
    p = Path(_text(where, value))
    p = p if p.is_absolute() else base / p
    if not p.is_file():
        raise ParameterError(where, f"no such file {str(p)!r}")
    return p


def _model_reference(base: Path, where: str, value: Any) -> str:
    """A preset name as it is, a path made relative to the study file's directory."""
    text = _text(where, value)
    if text.endswith(".toml") or "/" in text:
        return str(_file(base, where, text))
    return text


def _check_keys(path: str, tree: dict) -> None:
    for name, body in tree.items():
        if name not in SECTIONS:
            raise ParameterError(
                f"{path}: [{name}]",
                f"unknown section (allowed: {', '.join(SECTIONS)})",
            )
        allowed = SECTIONS[name]
        many = name in _ARRAYS
        if many and not (isinstance(body, list) and all(isinstance(b, dict) for b in body)):
            raise ParameterError(f"{path}: {name}", f"write it as [[{name}]] tables")
        if not many and not isinstance(body, dict):
            raise ParameterError(f"{path}: {name}", f"write it as a [{name}] table")
        if allowed is None:
            continue
        for i, b in enumerate(body if many else [body]):
            for key in b:
                if key not in allowed:
                    raise ParameterError(
                        _where(path, name, key, i if many else None),
                        f"unknown key (allowed: {', '.join(allowed)})",
                    )


def loads_study(text: str, path: str | Path = "study.toml") -> Study:
    """Parse a study from its TOML ``text``; relative paths are taken from ``path``'s folder."""
    path = Path(path)
    name = str(path)
    base = path.parent
    try:
        tree = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(name, f"not valid TOML: {exc}") from None
    _check_keys(name, tree)
    meta = tree.get("study", {})
    model = tree.get("model")
    if model is None or "file" not in model:
        raise ParameterError(f"{name}: [model] file", "required: a preset name or a .toml model")
    model_ref = _model_reference(base, f"{name}: [model] file", model["file"])
    overrides = _overrides(f"{name}: [model] set", model.get("set", []))

    grid = None
    if "map" in tree:
        m = tree["map"]

        def wm(key):
            return _where(name, "map", key)

        if "speed" not in m:
            raise ParameterError(wm("speed"), "required: [start, stop, count] in rad/s")
        speed = _range(wm("speed"), m["speed"], positive=True)
        kinds = [k for k in ("pressure", "normal_force") if k in m]
        if len(kinds) != 1:
            raise ParameterError(wm(None), "needs pressure [bar] or normal_force [N] (one of them)")
        load = _range(wm(kinds[0]), m[kinds[0]])
        exhaustive = m.get("exhaustive", False)
        if not isinstance(exhaustive, bool):
            raise ParameterError(wm("exhaustive"), f"expected true or false, got {exhaustive!r}")
        tile_lines = m.get("tile_lines", 4)
        if isinstance(tile_lines, bool) or not isinstance(tile_lines, int) or tile_lines < 1:
            raise ParameterError(wm("tile_lines"), f"expected an integer >= 1, got {tile_lines!r}")
        grid = MapRequest(speed, load, kinds[0], exhaustive, tile_lines)

    measured = None
    if "measured" in tree:
        if "points" not in tree["measured"]:
            raise ParameterError(_where(name, "measured", "points"), "required: a CSV file")
        measured = _file(base, _where(name, "measured", "points"), tree["measured"]["points"])

    variants = []
    for i, v in enumerate(tree.get("variants", [])):
        label = _text(_where(name, "variants", "label", i), v.get("label", f"variant {i + 1}"))
        if "set" not in v:
            raise ParameterError(_where(name, "variants", "set", i), "required: the overrides")
        variants.append(Variant(label, _overrides(_where(name, "variants", "set", i), v["set"])))

    points = []
    for i, p in enumerate(tree.get("points", [])):

        def wp(key, i=i):
            return _where(name, "points", key, i)

        if "speed" not in p:
            raise ParameterError(wp("speed"), "required: the motor speed in rad/s")
        speed = _number(wp("speed"), p["speed"], positive=True)
        kind, load = _load(wp, p, required=True)
        points.append(
            OperatingPoint(
                _text(wp("label"), p.get("label", f"point {i + 1}")),
                speed,
                load,
                kind,
                _number(wp("duration"), p.get("duration", 1.0), positive=True),
                _number(wp("sample_rate"), p.get("sample_rate", 5000.0), positive=True),
            )
        )

    bifurcations = []
    for i, b in enumerate(tree.get("bifurcation", [])):

        def wb(key, i=i):
            return _where(name, "bifurcation", key, i)

        sweep = b.get("sweep")
        if sweep not in ("speed", "pressure", "normal_force"):
            raise ParameterError(
                wb("sweep"), f"expected speed, pressure or normal_force, got {sweep!r}"
            )
        if "values" not in b:
            raise ParameterError(wb("values"), "required: [start, stop, count]")
        values = _range(wb("values"), b["values"], positive=sweep == "speed")
        held: dict[str, float] = {}
        for key in ("speed", "pressure", "normal_force"):
            if key in b:
                if key == sweep:
                    raise ParameterError(wb(key), "is the swept quantity; give it in values")
                held[key] = _number(wb(key), b[key], positive=key == "speed")
        if sweep == "speed" and len(held) > 1:
            raise ParameterError(wb(None), "give pressure or normal_force, not both")
        if sweep != "speed" and set(held) - {"speed"}:
            raise ParameterError(wb(None), "a load sweep holds the speed only")
        label = _text(wb("label"), b.get("label", f"along {sweep}"))
        bifurcations.append(BifurcationRequest(label, sweep, values, held))

    frf = None
    if "frf" in tree:
        f = dict(tree["frf"])
        if "file" not in f:
            raise ParameterError(_where(name, "frf", "file"), "required: an FRF file (UFF 58, ...)")
        f["file"] = _file(base, _where(name, "frf", "file"), f["file"])
        modes = f.get("modes", "auto")
        if modes != "auto" and (isinstance(modes, bool) or not isinstance(modes, int) or modes < 1):
            raise ParameterError(
                _where(name, "frf", "modes"), f"expected auto or >= 1, got {modes!r}"
            )
        f["modes"] = modes
        if "band" in f:
            band = f["band"]
            if not (isinstance(band, list) and len(band) == 2):
                raise ParameterError(_where(name, "frf", "band"), "expected [low, high] in Hz")
            lo = _number(_where(name, "frf", "band"), band[0], nonnegative=True)
            hi = _number(_where(name, "frf", "band"), band[1], positive=True)
            if not hi > lo:
                raise ParameterError(_where(name, "frf", "band"), "needs high > low")
            f["band"] = (lo, hi)
        frf = f

    identification = None
    if "identification" in tree:
        identification = _identification(base, name, dict(tree["identification"]))

    return Study(
        path=path,
        text=text,
        title=_text(f"{name}: [study] title", meta.get("title", path.stem)),
        description=_text(f"{name}: [study] description", meta.get("description", "")),
        model=model_ref,
        overrides=overrides,
        map=grid,
        measured=measured,
        variants=tuple(variants),
        points=tuple(points),
        bifurcations=tuple(bifurcations),
        frf=frf,
        identification=identification,
        continuation=tree.get("continuation"),
    )


def _identification(base: Path, name: str, d: dict) -> dict:
    """``[identification]``: a finished one (``record`` and the identified ``model``) to
    show, or one to run (``recording`` with the options of ``creepgroan identify friction``;
    ``model`` then gives the structure, the study's model by default)."""

    def w(key):
        return _where(name, "identification", key)

    if "recording" in d:
        if "record" in d:
            raise ParameterError(w("record"), "give record (a finished one) or recording, not both")
        d["recording"] = _file(base, w("recording"), d["recording"])
        if "channels" in d:
            d["channels"] = _file(base, w("channels"), d["channels"])
        if "model" in d:
            d["model"] = _model_reference(base, w("model"), d["model"])
        d["method"] = _text(w("method"), d.get("method", "cma"))
        for key in ("seed", "max_evaluations", "workers"):
            if key in d:
                v = d[key]
                low = 0 if key == "seed" else 1
                if isinstance(v, bool) or not isinstance(v, int) or v < low:
                    raise ParameterError(w(key), f"expected an integer >= {low}, got {v!r}")
        if "window" in d:
            win = d["window"]
            if isinstance(win, str):
                d["window"] = win
            elif isinstance(win, list) and len(win) == 2:
                lo = _number(w("window"), win[0], nonnegative=True)
                hi = _number(w("window"), win[1], positive=True)
                if not hi > lo:
                    raise ParameterError(w("window"), "needs end > start")
                d["window"] = (lo, hi)
            else:
                raise ParameterError(w("window"), f"expected [start, end] in s, got {win!r}")
        sets = d.get("set", [])
        if not isinstance(sets, list) or not all(isinstance(x, str) for x in sets):
            raise ParameterError(w("set"), 'expected a list of "section.key=value" strings')
        d["set"] = tuple(sets)
        return d
    extra = sorted(k for k in d if k not in ("record", "model", "label"))
    if extra:
        raise ParameterError(w(extra[0]), "belongs to an identification to run: give recording")
    for key in ("record", "model"):
        if key not in d:
            raise ParameterError(
                w(key),
                "required: the measured record and the identified model file (or a "
                "recording to identify from)",
            )
    d["record"] = _file(base, w("record"), d["record"])
    d["model"] = _model_reference(base, w("model"), d["model"])
    return d


def load_study(path: str | Path) -> Study:
    """Read and check the study file at ``path``."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(
            str(path), f"cannot read the study ({exc.__class__.__name__})"
        ) from None
    return loads_study(text, p)
