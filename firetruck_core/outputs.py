"""The trucks' outputs: what each metric of `firetruck_core.metrics.METRICS` is, and its unit.

The one table of them: the truck model objects declare their outputs from it (every name
METRICS holds, with its unit), the store records them, the reports say them. A metric added
to METRICS needs its line here (tests/test_protocol.py checks that every one has).
"""

from __future__ import annotations

# name -> (unit, what it is)
OUTPUTS = {
    "rms": ("m/s²", "the spec's RMS of x_m''"),
    "rms_wk": ("m/s²", "the ISO 2631-1 Wk-weighted RMS of x_m''"),
    "vdv_wk": ("m/s^1.75", "the Wk-weighted vibration dose value of x_m''"),
    "crest_wk": ("1", "the crest factor of the Wk-weighted x_m'' (peak over RMS)"),
    "peak": ("m/s²", "the largest |x_m''|"),
    "tire_load_f": ("1", "road holding: the RMS of the front dynamic tire force over the "
                         "static front wheel load"),
    "tire_load_r": ("1", "road holding: the RMS of the rear dynamic tire force over the "
                         "static rear wheel load"),
    "travel_f": ("m", "rattle space: the largest |front suspension deflection - static|"),
    "travel_r": ("m", "rattle space: the largest |rear suspension deflection - static|"),
}


def unit(name: str) -> str:
    """The unit of the truck output `name` (KeyError for a metric without its line here)."""
    return OUTPUTS[name][0]


def description(name: str) -> str:
    """What the truck output `name` is, in words."""
    return OUTPUTS[name][1]
