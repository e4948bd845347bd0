"""What a study's outputs and parameters are, for the reports: names, units, declarations.

The trucks' outputs (firetruck_core.metrics.METRICS) and parameters have the spec's names
and units; a model of yours has what it declares of itself (`units`, `output`,
`output_unit`, recorded in the store's settings).
"""

from __future__ import annotations

from firetruck_core.metrics import METRIC_UNITS
from firetruck_core.parameters import SPEC_BY_NAME

# The outputs a study can be analysed by (firetruck_core.metrics.METRICS): what each is; its
# unit is METRIC_UNITS'.
OUTPUTS = {name: (what, METRIC_UNITS[name]) for name, what in (
    ("rms", "the spec's RMS of x_m''"),
    ("rms_wk", "the ISO 2631-1 Wk-weighted RMS of x_m''"),
    ("vdv_wk", "the Wk-weighted vibration dose value of x_m''"),
    ("crest_wk", "the crest factor of the Wk-weighted x_m'' (peak over RMS)"),
    ("peak", "the largest |x_m''|"),
    ("tire_load_f", "road holding: the RMS of the front dynamic tire force over the static "
                    "front wheel load"),
    ("tire_load_r", "road holding: the RMS of the rear dynamic tire force over the static "
                    "rear wheel load"),
    ("travel_f", "rattle space: the largest |front suspension deflection - static|"),
    ("travel_r", "rattle space: the largest |rear suspension deflection - static|"))}


def symbol(output: str) -> str:
    """The output's name in the report's formulas: RMS (the spec's) or the metric's name."""
    return "RMS" if output == "rms" else output


def declared(report: dict) -> dict:
    """What the reference model declares of itself in the store (a user's model: `units`,
    `output`, `output_unit`; empty for the trucks, whose units are the spec's)."""
    prov = report["provenance"]
    return {} if report["trucks"] else prov["settings"][prov["plan"]["models"][0]]


def unit_of(param: str, report: dict) -> str | None:
    """A parameter's unit: the spec's for the trucks, the model's own declaration otherwise."""
    if report["trucks"]:
        return SPEC_BY_NAME[param].unit if param in SPEC_BY_NAME else None
    return declared(report).get("units", {}).get(param)
