"""Files: model files, presets, NetCDF results, measurements, FRFs.

Its public names (listed in __init__.pyi) load lazily, module by module.
"""

from creepgroan._lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, __file__)
