"""Misbehaving user models of issue #30 (`--model models_hostile:NAME`): each breaks one
promise of the protocol of compare.engine.models the way a user's model might."""

import os
import sys

import numpy as np


class RaisingParameters:
    """A model whose `parameters` property raises (as one reading a missing config file)."""

    @property
    def parameters(self):
        raise KeyError("config.toml has no [parameters]")

    def __call__(self, x: dict) -> float:
        return 1.0


raising_parameters = RaisingParameters()


def closes_stdout(x: dict) -> float:
    """Closes the process's standard output (file descriptor 1), then returns a number."""
    try:
        os.close(1)
    except OSError:  # closed by an earlier run
        pass
    return x["x"]


closes_stdout.parameters = {"x": 1.0}


def exits_3(x: dict) -> float:
    """Calls sys.exit(3) in its run (3 is the tool's 'cannot write' code)."""
    sys.exit(3)


exits_3.parameters = {"x": 1.0}


class Series:
    """x, with a time series `response` of `n` samples on the time grid of 11 (the
    reference's when n = 11): n = 10 is a series of another length."""

    parameters = {"x": 1.0}

    def __init__(self, n: int):
        self.n = n

    def __call__(self, x: dict) -> float:
        return x["x"]

    def response(self, x: dict):
        t = np.linspace(0.0, 1.0, 11)
        return t, x["x"] * np.sin(np.linspace(0.0, 1.0, self.n))


series_11 = Series(11)
series_10 = Series(10)


def negative_estimate(x: dict):
    """x, ok, with an error estimate of -1.0 (a model's "unknown")."""
    from compare.engine.models import Outcome

    return Outcome(x["x"], "ok", "", -1.0)


negative_estimate.parameters = {"x": 1.0}


def huge(x: dict) -> float:
    """Outputs near the largest float (1e308 x x): a report's figure axes must still work."""
    return 1e308 * x["x"]


huge.parameters = {"x": 1.0}


class Wide:
    """sum_i w_i x_i over `n` parameters x0..x{n-1} (base 1), w_i = i + 1: a model of many
    parameters whose most sensitive are the last (SI of x_i over 1 %: w_i / sum w)."""

    def __init__(self, n: int):
        self.parameters = {f"x{i}": 1.0 for i in range(n)}
        self.weights = {f"x{i}": float(i + 1) for i in range(n)}

    def __call__(self, x: dict) -> float:
        return sum(w * x[name] for name, w in self.weights.items())


wide_1000 = Wide(1000)
wide_100 = Wide(100)
