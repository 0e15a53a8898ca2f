"""Former name of :mod:`creepgroan.io.suggest` (kept for modules inside ``io``)."""

from creepgroan.io.suggest import did_you_mean, type_name, unknown

__all__ = ["did_you_mean", "type_name", "unknown"]
