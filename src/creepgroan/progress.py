"""One progress interface for every long computation.

Every function that runs long takes ``progress``: None (the default) or a callable
``progress(done, total)``. ``done`` and ``total`` are in the unit of the work: simulated
seconds for runs in time (:func:`creepgroan.simulate`, the ramps, the voltage ramps, the
co-simulation of a manoeuvre), a count for counted work (map tiles, dither maps, variants,
frequencies, the bristle identification's simulations). ``done`` never decreases and the
last call has ``done == total``. Passing a callable never changes the result: the work is
cut into pieces the same way with or without one.

:class:`ProgressBar` is the meter the command line uses: a tqdm bar on stderr, drawn only on
a terminal and never under CI (``CI`` set in the environment); tqdm loads on its first call.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable

__all__ = ["Progress", "ProgressBar", "part"]

#: The type of a progress callable: ``progress(done, total)``.
Progress = Callable[[float, float], None]


def part(progress: Progress | None, start: float, stop: float, total: float) -> Progress | None:
    """A progress callable for a piece of a larger job.

    The piece's own ``(done, total)`` maps linearly onto ``start .. stop`` of the larger
    job's ``total``.

    Parameters
    ----------
    progress : callable or None
        The larger job's progress; None gives None.
    start, stop : float
        Where the piece begins and ends in the larger job's units.
    total : float
        The larger job's total.
    """
    if progress is None:
        return None

    def piece(done: float, of: float) -> None:
        fraction = done / of if of > 0 else 1.0
        progress(start + (stop - start) * fraction, total)

    return piece


class ProgressBar:
    """A progress callable drawing a tqdm bar on stderr.

    Parameters
    ----------
    desc : str
        The bar's label.
    unit : str, optional
        The unit of ``done`` and ``total`` (``"s"`` for runs in time).
    postfix : callable, optional
        Returns a short text shown after the bar (e.g. the best objective so far).
    enabled : bool, optional
        False: calls do nothing.

    Notes
    -----
    The bar appears on the first call (tqdm imported then), only when stderr is a terminal
    and ``CI`` is not set; :meth:`close` (or leaving the ``with`` block) removes it.
    """

    def __init__(
        self,
        desc: str,
        unit: str = "it",
        postfix: Callable[[], str] | None = None,
        enabled: bool = True,
    ) -> None:
        self.desc = desc
        self.unit = unit
        self.postfix = postfix
        self.enabled = enabled
        self._bar = None

    def __call__(self, done: float, total: float) -> None:
        if not self.enabled:
            return
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(
                total=total,
                desc=self.desc,
                unit=self.unit,
                file=sys.stderr,
                leave=False,
                disable=True if os.environ.get("CI") else None,
            )
        self._bar.total = max(self._bar.total or 0, total, done)
        self._bar.n = done
        if self.postfix is not None:
            self._bar.set_postfix_str(self.postfix(), refresh=False)
        self._bar.refresh()

    def close(self) -> None:
        """Remove the bar."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
