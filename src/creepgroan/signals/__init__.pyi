"""Signal processing: spectra, stick-slip phases, events, derivatives."""

from .derivative import derivative as derivative
from .derivative import lowpass as lowpass
from .derivative import torsion_rate as torsion_rate
from .events import Detection as Detection
from .events import GroanEvent as GroanEvent
from .events import detect as detect
from .events import find_events as find_events
from .events import pad_impulses as pad_impulses
from .segmentation import Segmentation as Segmentation
from .segmentation import segment_stick_slip as segment_stick_slip
from .spectrum import amplitude_spectrum as amplitude_spectrum
from .spectrum import dominant_frequency as dominant_frequency
from .spectrum import find_peaks as find_peaks
from .stft import (
    spectrogram as spectrogram,
)
from .stickslip import Summary as Summary
from .stickslip import analysis_window as analysis_window
from .stickslip import count_cycles as count_cycles
from .stickslip import stick_fraction as stick_fraction
from .stickslip import stick_segments as stick_segments
from .stickslip import summarize as summarize
