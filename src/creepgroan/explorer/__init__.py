"""The interactive map explorer: a local web page over one model (``creepgroan explore``).

:class:`Explorer` (in :mod:`creepgroan.explorer.session`) holds the state and does the work
through the library; :func:`creepgroan.explorer.app.serve` puts its page (Dash) on a local
address. Importing this package loads no web library; :mod:`creepgroan.explorer.app` does.
"""

from creepgroan.explorer.session import PARAMETERS, Explorer

__all__ = ["PARAMETERS", "Explorer"]
