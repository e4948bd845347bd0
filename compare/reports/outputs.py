"""What a study's outputs and parameters are, for the reports: names, units, words.

A store of format 4 records its outputs (name -> unit) as the models declared them; an
older store's are the trucks' (firetruck_core.outputs: the spec's names and units) or, for a
model of yours, what it declared of its one output (`output`, `output_unit`, in the
store's settings). Every word a report says of an output comes from here: its name, its
unit, what it is, and the symbol its formulas use ("RMS" only for the trucks' RMS).
"""

from __future__ import annotations

from firetruck_core import outputs as truck_outputs
from firetruck_core.parameters import SPEC_BY_NAME

# The trucks' outputs: name -> (what it is, unit) (firetruck_core.outputs, the one table).
OUTPUTS = {name: (about, unit) for name, (unit, about) in truck_outputs.OUTPUTS.items()}


def symbol(output: str | None) -> str:
    """The output's name in the report's formulas: RMS for the spec's RMS, else its name."""
    return "RMS" if output in (None, "rms") else output


def declared(report: dict) -> dict:
    """What the reference model declares of itself in the store (a user's model: `units`,
    `outputs` or `output` and `output_unit`; empty for the trucks, whose units are the
    spec's)."""
    prov = report["provenance"]
    return {} if report["trucks"] else prov["settings"][prov["plan"]["models"][0]]


def describe(provenance: dict, output: str, trucks: bool) -> dict:
    """The output `output` of a store: ``name``, ``unit`` (may be ""), ``about`` (what it
    is, in words; "" where nothing says), ``symbol`` (its name in formulas).

    Parameters
    ----------
    provenance : dict
        The store's record.
    output : str
        One of its outputs.
    trucks : bool
        Whether it is a store of the trucks (their table says what each output is).

    Returns
    -------
    dict

    Example
    -------
    >>> describe({"outputs": {"angle": {"unit": "rad", "nonnegative": False}}}, "angle",
    ...          False)["unit"]
    'rad'
    """
    about, unit = OUTPUTS.get(output, ("", "")) if trucks else ("", "")
    if "outputs" in provenance:
        unit = provenance["outputs"][output]["unit"]
    elif not trucks:
        own = provenance["settings"][provenance["plan"]["models"][0]]
        name = own.get("output")
        unit = own.get("output_unit") or ""
        about = f"the model's value: {name}" if name else "the model's value"
    return {"name": output, "unit": unit, "about": about, "symbol": symbol(output)}


def unit_of(param: str, report: dict) -> str | None:
    """A parameter's unit: the spec's for the trucks, the model's own declaration otherwise."""
    if report["trucks"]:
        return SPEC_BY_NAME[param].unit if param in SPEC_BY_NAME else None
    return declared(report).get("units", {}).get(param)


def rename_keys(data, output: str):
    """`data` (a report's JSON) with its keys named after `output`: ``max_rms_rel_diff`` and
    ``rms_rel_diff`` become ``max_OUTPUT_rel_diff`` and ``OUTPUT_rel_diff`` (unchanged for
    the RMS)."""
    if output == "rms":
        return data
    if isinstance(data, dict):
        return {_renamed(k, output): rename_keys(v, output) for k, v in data.items()}
    if isinstance(data, list):
        return [rename_keys(v, output) for v in data]
    return data


def _renamed(key, output: str):
    if key == "max_rms_rel_diff":
        return f"max_{output}_rel_diff"
    if key == "rms_rel_diff":
        return f"{output}_rel_diff"
    return key


def file_stem(output: str) -> str:
    """An output's name as a part of a file name: letters, digits, `.`, `_` and `-` kept,
    anything else (a slash, a blank) `_`."""
    return "".join(c if c.isascii() and (c.isalnum() or c in "._-") else "_" for c in output)


def report_file(name: str, report: dict) -> str:
    """The file `name` ("report.md", "si.png", "morris.png") of the report of
    `report["output"]`: as named for the store's default output (its first), and
    ``STEM-OUTPUT.EXT`` for another, so that a report of each output has its own files.

    Example
    -------
    >>> report_file("report.md", {"output": "apex", "outputs": ("range", "apex")})
    'report-apex.md'
    >>> report_file("si.png", {"output": "range", "outputs": ("range", "apex")})
    'si.png'
    """
    if report["output"] == report["outputs"][0]:
        return name
    stem, dot, ext = name.rpartition(".")
    return f"{stem}-{file_stem(report['output'])}{dot}{ext}"


def value_figure(report: dict) -> str:
    """The OAT figure of the output against each parameter: named by the output (the
    trucks' RMS: rms.png), ``output-NAME.png`` where that would be an SI figure's name."""
    stem = file_stem(report["output"])
    return f"output-{stem}.png" if stem == "si" or stem.startswith("si-") else f"{stem}.png"
