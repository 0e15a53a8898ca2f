"""Helpers shared by the subcommands: numbers, ramps, and the output transaction.

Every command that writes files declares them at its start through :class:`Outputs`::

    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)      # checked and reserved now
        plot = outs.file("--plot", args.plot, PICTURES)
        ...                                             # the work
        write_netcdf(ds, out)                           # written to the reserved temporary
        save_map_plot(ds, plot)
    # here every output has been renamed into place, or none exists

Reserving an output creates its temporary file beside the target (``O_CREAT | O_EXCL``),
so an unwritable place (``/proc``, a read-only mount, a missing or non-directory parent,
a suffix the writer does not know) fails before any work, as one ``error:`` line. When the
block ends normally the temporaries are renamed onto their targets; when anything fails
(an error, Ctrl-C, SIGTERM) every file the command created is removed again.
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import signal
import threading
import uuid
from pathlib import Path

from creepgroan.errors import ParameterError, Terminated
from creepgroan.models import Schedule

#: File name suffixes of each kind of output. A result (``--out``) is written by
#: :func:`creepgroan.io.netcdf.write_netcdf` in the format of its suffix: NetCDF-4, CSV or
#: MATLAB; any other suffix is refused before the work.
NETCDF = (".nc", ".nc4", ".csv", ".mat")
RESULTS = NETCDF
PICTURES = (".png", ".pdf", ".svg")
TOML = (".toml",)


def number(option: str, text: str, *, positive: bool = False, nonnegative: bool = False) -> float:
    try:
        x = float(text)
    except ValueError:
        raise ParameterError(option, f"expected a number, got {text!r}") from None
    if not math.isfinite(x):
        raise ParameterError(option, f"must be finite, got {text!r}")
    if positive and x <= 0:
        raise ParameterError(option, f"must be > 0, got {text!r}")
    if nonnegative and x < 0:
        raise ParameterError(option, f"must be >= 0, got {text!r}")
    return x


def integer(option: str, text: str, *, minimum: int | None = None) -> int:
    """An integer option (``--workers 3``); ``minimum`` inclusive."""
    try:
        n = int(text)
    except (TypeError, ValueError):
        raise ParameterError(option, f"expected an integer, got {text!r}") from None
    if minimum is not None and n < minimum:
        raise ParameterError(option, f"must be an integer >= {minimum}, got {text!r}")
    return n


def level(option: str, text: str | None, duration: float) -> float | Schedule | None:
    """A constant ``X`` or a linear ramp ``A:B`` over the whole run."""
    if text is None:
        return None
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 2:
            raise ParameterError(option, f"expected a number or a ramp A:B, got {text!r}")
        a = number(option, parts[0], nonnegative=True)
        b = number(option, parts[1], nonnegative=True)
        return Schedule.ramp(0.0, duration, a, b)
    return number(option, text, nonnegative=True)


# ----------------------------------------------------------------------------------------
# Outputs as one transaction
# ----------------------------------------------------------------------------------------


def _os_reason(exc: OSError) -> str:
    return exc.strerror or exc.__class__.__name__


def _temp_name(target: Path, suffix: str = "") -> str:
    return f".{target.name}.{os.getpid()}-{uuid.uuid4().hex[:8]}.partial{suffix}"


class _Entry:
    def __init__(self, option: str, target: Path, temp: Path, is_dir: bool) -> None:
        self.option = option
        self.target = target
        self.temp = temp
        self.is_dir = is_dir
        self.existed = target.exists()


class Outputs:
    """The files of one command, checked and reserved at the start, committed at the end.

    Use as a context manager (see the module docstring). :meth:`file` and
    :meth:`directory` return the temporary path to write into (``None`` for an
    option that was not given). On a normal exit every temporary is renamed onto its
    target; on any exception all of them (and the paths given to :meth:`created`) are
    removed, and an ``OSError`` becomes a :class:`~creepgroan.errors.ParameterError`
    naming the option. While the block runs, SIGTERM raises
    :class:`~creepgroan.errors.Terminated` (a ``KeyboardInterrupt``) in the main thread,
    so a plain ``kill`` cleans up like Ctrl-C.
    """

    def __init__(self) -> None:
        self._entries: list[_Entry] = []
        self._created: list[Path] = []
        self._previous_handler = None

    # -- declaring ---------------------------------------------------------------------

    def file(self, option: str, path: str | os.PathLike | None, suffixes: tuple[str, ...]):
        """Check and reserve the output file ``path``; returns the temporary to write."""
        if path is None:
            return None
        target = Path(path)
        if target.suffix.lower() not in suffixes:
            raise ParameterError(
                option,
                f"expected a file name ending in {' or '.join(suffixes)}, got {str(path)!r}",
            )
        self._check_place(option, target)
        if target.is_dir():
            raise ParameterError(option, f"{str(path)!r} is a directory; give a file name")
        self._check_unique(option, target)
        temp = target.parent / _temp_name(target, target.suffix)
        try:
            os.close(os.open(temp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
        except OSError as exc:
            raise ParameterError(option, f"cannot write {str(path)!r}: {_os_reason(exc)}") from None
        self._entries.append(_Entry(option, target, temp, False))
        return str(temp)

    def directory(self, option: str, path: str | os.PathLike | None):
        """Check and reserve an output directory; returns the temporary directory to fill.

        Missing parents are created at the commit; files in an existing directory are
        replaced one by one, others there are left alone.
        """
        if path is None:
            return None
        target = Path(path)
        if target.exists() and not target.is_dir():
            raise ParameterError(option, f"{str(path)!r} exists and is not a directory")
        self._check_unique(option, target)
        base = target if target.is_dir() else self._existing_ancestor(option, target)
        temp = base / _temp_name(target)
        try:
            temp.mkdir()
        except OSError as exc:
            raise ParameterError(option, f"cannot write {str(path)!r}: {_os_reason(exc)}") from None
        self._entries.append(_Entry(option, target, temp, True))
        return str(temp)

    def created(self, path: str | os.PathLike) -> None:
        """A path the work itself creates; removed if the command fails."""
        self._created.append(Path(path))

    def forget(self, path: str | os.PathLike) -> None:
        """Keep ``path`` even if the command fails (e.g. checkpoints worth resuming)."""
        p = Path(path)
        self._created = [c for c in self._created if c != p]

    def _check_unique(self, option: str, target: Path) -> None:
        for e in self._entries:
            if e.target.resolve() == target.resolve():
                raise ParameterError(option, f"{str(target)!r} is also given to {e.option}")

    @staticmethod
    def _check_place(option: str, target: Path) -> None:
        parent = target.parent if str(target.parent) else Path(".")
        if not parent.exists():
            raise ParameterError(option, f"directory {str(parent)!r} does not exist")
        if not parent.is_dir():
            raise ParameterError(option, f"{str(parent)!r} is not a directory")

    @staticmethod
    def _existing_ancestor(option: str, target: Path) -> Path:
        p = target.parent if str(target.parent) else Path(".")
        while not p.exists():
            p = p.parent
        if not p.is_dir():
            raise ParameterError(option, f"{str(p)!r} is not a directory")
        return p

    # -- the transaction ---------------------------------------------------------------

    def __enter__(self) -> Outputs:
        if threading.current_thread() is threading.main_thread():
            self._previous_handler = signal.signal(signal.SIGTERM, _raise_terminated)
        return self

    def __exit__(self, kind, exc, tb) -> bool:
        try:
            if kind is None:
                try:
                    self._commit()
                except OSError as err:
                    error = self._as_error(err)
                    self.rollback()
                    raise error from None
                return False
            # a reader gone away (`| head`) is not a file problem: main() ends quietly
            io_error = isinstance(exc, OSError) and not isinstance(exc, BrokenPipeError)
            error = self._as_error(exc) if io_error else None
            self.rollback()
            if error is not None:
                raise error from None
            return False
        finally:
            if self._previous_handler is not None:
                signal.signal(signal.SIGTERM, self._previous_handler)
                self._previous_handler = None

    def _as_error(self, exc: OSError) -> ParameterError:
        name = str(exc.filename or "")
        for e in self._entries:
            mine = name == str(e.temp) or name.startswith(str(e.temp) + os.sep)
            if name and (mine or name in (str(e.target), str(e.target.parent))):
                why = _os_reason(exc)
                return ParameterError(e.option, f"cannot write {str(e.target)!r}: {why}")
        return ParameterError(name or "output", f"cannot write: {_os_reason(exc)}")

    def _commit(self) -> None:
        done: list[_Entry] = []
        try:
            for e in self._entries:
                if e.is_dir:
                    self._commit_directory(e)
                else:
                    os.replace(e.temp, e.target)
                done.append(e)
        except OSError:
            for e in done:
                if not e.existed:
                    _remove(e.target)
            raise
        self._entries = []
        self._created = []

    @staticmethod
    def _commit_directory(e: _Entry) -> None:
        if not e.target.exists():
            e.target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(e.temp, e.target)
            return
        for item in sorted(e.temp.iterdir()):
            os.replace(item, e.target / item.name)
        e.temp.rmdir()

    def rollback(self) -> None:
        """Remove every temporary and every path declared with :meth:`created`."""
        for e in self._entries:
            _remove(e.temp)
        for p in self._created:
            _remove(p)
        self._entries = []
        self._created = []


def _remove(path: Path) -> None:
    with contextlib.suppress(OSError):
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        elif path.exists() or path.is_symlink():
            path.unlink()


def _raise_terminated(signum, frame) -> None:
    raise Terminated("terminated (SIGTERM)")


@contextlib.contextmanager
def sigterm_as_interrupt():
    """While active (main thread only), SIGTERM raises :class:`Terminated`."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def save_figure(fig, path: str, *, dpi: int = 150) -> None:
    """Save a matplotlib figure to ``path`` (a reserved temporary), format from its suffix."""
    from creepgroan.plot.files import save_figure as save

    save(fig, path, dpi=dpi)


def parse_range(option: str, text: str) -> tuple[float, float, int]:
    """``A:B:N`` -> (A, B, N): N points from A to B inclusive."""
    parts = text.split(":")
    if len(parts) != 3:
        raise ParameterError(option, f"expected A:B:N (N points from A to B), got {text!r}")
    a = number(option, parts[0], nonnegative=True)
    b = number(option, parts[1], nonnegative=True)
    try:
        n = int(parts[2])
    except ValueError:
        raise ParameterError(option, f"N must be an integer >= 1, got {parts[2]!r}") from None
    if n < 1:
        raise ParameterError(option, f"N must be >= 1, got {n}")
    if n > 1 and not b > a:
        raise ParameterError(option, f"needs B > A for N > 1, got {text!r}")
    if n == 1 and a != b:
        raise ParameterError(option, "N = 1 needs A = B")
    return a, b, n
