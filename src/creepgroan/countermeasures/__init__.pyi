"""Countermeasures against creep groan: dither, damping, drive manoeuvres, ABS."""

from .abs import AbsController as AbsController
from .abs import AbsSettings as AbsSettings
from .design import Envelope as Envelope
from .design import compare_variants as compare_variants
from .design import damping_study as damping_study
from .design import groan_risk as groan_risk
from .design import parameter_sweep as parameter_sweep
from .dither import ActivePad as ActivePad
from .dither import critical_amplitudes as critical_amplitudes
from .dither import critical_excitation as critical_excitation
from .dither import dither_maps as dither_maps
from .dither import simulate_excited as simulate_excited
from .dither import voltage_ramp as voltage_ramp
from .manoeuvre_file import (
    load_manoeuvre as load_manoeuvre,
)
from .vehicle import Manoeuvre as Manoeuvre
from .vehicle import Vehicle as Vehicle
from .vehicle import run_manoeuvre as run_manoeuvre
