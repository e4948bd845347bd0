"""User models for the tests, plugged in as `--model models_for_tests:NAME`.

A module of its own (not a test file) so that pool and Dask workers import the
models by name, as they would a user's. Each model has `parameters` (name ->
nominal value) and is called with a dict of values, returning a float: the
protocol of compare.engine.protocol, nothing more. Their indices are known in closed form
(see the tests).
"""

import math
import time


class Ishigami:
    """Ishigami and Homma (1990): f = sin x1 + a sin^2 x2 + b x3^4 sin x1, x_i ~ U(-pi, pi)."""

    parameters = {"x1": 0.0, "x2": 0.0, "x3": 0.0}

    def __init__(self, a: float, b: float):
        self.a, self.b = a, b

    def __call__(self, x: dict) -> float:
        return (math.sin(x["x1"]) + self.a * math.sin(x["x2"]) ** 2
                + self.b * x["x3"] ** 4 * math.sin(x["x1"]))


ishigami = Ishigami(a=7.0, b=0.1)

LINEAR_A = {"x1": 1.0, "x2": -2.0, "x3": 4.0}


def linear(x: dict) -> float:
    """sum a_i x_i: no interactions, so S1 = ST (and every elementary effect is a_i (hi - lo))."""
    return sum(a * x[name] for name, a in LINEAR_A.items())


linear.parameters = {"x1": 1.0, "x2": 1.0, "x3": 1.0}


def product(x: dict) -> float:
    """x1 x2 + x3: the product term is an interaction of x1 and x2."""
    return x["x1"] * x["x2"] + x["x3"]


product.parameters = {"x1": 0.5, "x2": 0.5, "x3": 0.5}


def linear_failing_above(x: dict) -> float:
    """`linear`, but it raises where x1 > 1.5 (as a solver that gives up would)."""
    if x["x1"] > 1.5:
        raise RuntimeError(f"no convergence at x1 = {x['x1']:g}")
    return linear(x)


linear_failing_above.parameters = linear.parameters


def slow_ishigami(x: dict) -> float:
    """`ishigami`, 20 ms per call: a study long enough to be killed in the middle."""
    time.sleep(0.02)
    return ishigami(x)


slow_ishigami.parameters = Ishigami.parameters


def named_like_a_column(x: dict) -> float:
    """A model whose parameter has the name of a column of the global table."""
    return x["output"]


named_like_a_column.parameters = {"output": 1.0}


class Misbehaving:
    """A model whose `evaluate` returns what `kind` names at x < 1 (an honest ok above):
    an ok Outcome with a NaN or an infinite output, a string, an unknown status, or an
    ok Outcome whose output is no number."""

    parameters = {"x": 1.0}

    def __init__(self, kind: str):
        self.kind, self.name = kind, f"misbehaving_{kind}"

    def __call__(self, x: dict) -> float:
        return x["x"]

    def evaluate(self, x: dict):
        from compare.engine.models import Outcome

        if x["x"] >= 1:
            return Outcome(x["x"])
        return {"nan": Outcome(float("nan")), "inf": Outcome(float("inf")),
                "string": "ok", "status": Outcome(x["x"], "fine"),
                "text": Outcome("0.5")}[self.kind]


nan_outcome = Misbehaving("nan")
inf_outcome = Misbehaving("inf")
string_outcome = Misbehaving("string")


def nan_call(x: dict) -> float:
    """Returns NaN below x = 1 (as a model whose solver blew up without saying so)."""
    return float("nan") if x["x"] < 1 else x["x"]


nan_call.parameters = {"x": 1.0}


def badly_named(x: dict) -> float:
    """A model whose parameter's name holds a line break (no store can hold it as written)."""
    return x["a\nb"]


badly_named.parameters = {"a\nb": 1.0}


def truck_response(x: dict):
    """A model that returns a whole firetruck_core.Response (the analytic truck at speed v):
    the engine takes its RMS, status and error estimate."""
    import compare

    return compare.simulate("analytic", {"v": x["v"]})


truck_response.parameters = {"v": 50.0}


SOBOL_G_A = {"x1": 0.0, "x2": 1.0, "x3": 9.0}


def sobol_g(x: dict) -> float:
    """Sobol's G function, prod (|4 x_i - 2| + a_i) / (1 + a_i) on [0, 1]^3: V_i =
    1 / (3 (1 + a_i)^2), so its S1 and ST are known in closed form."""
    out = 1.0
    for name, a in SOBOL_G_A.items():
        out *= (abs(4 * x[name] - 2) + a) / (1 + a)
    return out


sobol_g.parameters = {"x1": 0.5, "x2": 0.5, "x3": 0.5}


def sum2(x: dict) -> float:
    """x1 + x2 on [0, 1]^3 (x3 has no effect): the output is triangular, and given x1 it is
    uniform on [x1, x1 + 1], so Borgonovo's delta is 1/3 for x1 and x2 and 0 for x3."""
    return x["x1"] + x["x2"]


sum2.parameters = {"x1": 0.5, "x2": 0.5, "x3": 0.5}


def only_x1(x: dict) -> float:
    """x1 alone (x2, x3 have no effect): on 10 equal slices of x1 the output's conditional
    distribution is uniform on the slice, so PAWN's KS distances are max(a, 0.9 - a) for the
    slice starting at a: median and mean 0.7, minimum 0.5, maximum 0.9."""
    return x["x1"]


only_x1.parameters = {"x1": 0.5, "x2": 0.5, "x3": 0.5}


def hangs(x: dict) -> float:
    """A model that never returns where x1 > 1.5 (a solver stuck in a loop); it declares a
    wall budget of 1 s per run."""
    while x["x1"] > 1.5:
        time.sleep(0.01)
    return linear(x)


hangs.parameters = linear.parameters
hangs.max_wall_s = 1.0
