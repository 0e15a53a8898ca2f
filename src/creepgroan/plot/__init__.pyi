"""Pictures (matplotlib, imported only when a picture is drawn)."""

from .basin import (
    plot_basin as plot_basin,
)
from .bifurcation import (
    plot_bifurcation as plot_bifurcation,
)
from .friction import (
    plot_friction_curves as plot_friction_curves,
)
from .maps import (
    plot_map as plot_map,
)
from .ramps import (
    plot_ramp as plot_ramp,
)
from .simulation import (
    save_simulation_plots as save_simulation_plots,
)
