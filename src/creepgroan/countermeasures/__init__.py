"""Countermeasures against creep groan: dither, damping, drive manoeuvres, ABS."""
