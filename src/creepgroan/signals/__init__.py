"""Signal processing: spectra, stick-slip phases, events, derivatives.

Its public names (listed in __init__.pyi) load lazily, module by module.
"""

from creepgroan._lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, __file__)
