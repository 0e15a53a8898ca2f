"""Identification from measurements: friction laws, FRF fitting, experimental maps, observer."""

from .bristle import BristleIdentification as BristleIdentification
from .bristle import identify_bristle as identify_bristle
from .coulomb import CoulombIdentification as CoulombIdentification
from .coulomb import identify_coulomb as identify_coulomb
from .experimental_map import BoundaryPoints as BoundaryPoints
from .experimental_map import ExperimentalMap as ExperimentalMap
from .experimental_map import experimental_map as experimental_map
from .experimental_map import fit_boundary as fit_boundary
from .experimental_map import map_from_measurements as map_from_measurements
from .experimental_map import read_boundary_points as read_boundary_points
from .frf import frf_dataset as frf_dataset
from .frf import h1_estimate as h1_estimate
from .frf_modes import ModeIdentification as ModeIdentification
from .frf_modes import identify_modes as identify_modes
from .lscf import lscf_poles as lscf_poles
from .lscf import stabilization_chart as stabilization_chart
from .modal_reduction import ModalFit as ModalFit
from .modal_reduction import fit_frf as fit_frf
from .observation import Observation as Observation
from .observation import observe_record as observe_record
from .observer import FrictionObserver as FrictionObserver
from .observer import observe as observe
