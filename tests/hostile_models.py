"""Models that try to fool the verification ladder (`verify --model hostile_models:NAME`).

Each is a small pair partner of `reference` (f = a + 2 b, parameters a, b) that does one
thing wrong: a series that is not finite, a response that raises, a run past its wall
budget, an exit from the process, prints on stdout, an accuracy member that is not one.
"""

from __future__ import annotations

import atexit
import os
import sys
import time

import numpy as np

PARAMETERS = {"a": 1.0, "b": 2.0}
T = np.linspace(0.0, 1.0, 11)


def _f(x: dict) -> float:
    return x["a"] + 2 * x["b"]


class Model:
    """f = a + 2 b."""

    parameters = dict(PARAMETERS)

    def __init__(self, name: str):
        self.name = name

    def __call__(self, x: dict) -> float:
        return _f(x)


class WithSeries(Model):
    """f = a + 2 b and a time series f sin(t)."""

    def response(self, x: dict):
        return T, _f(x) * np.sin(T)


reference = WithSeries("reference")


class NaNSeries(WithSeries):
    """The series is NaN at every point but the nominal one (or everywhere: `always`)."""

    def __init__(self, name, always=False, value=np.nan):
        super().__init__(name)
        self.always, self.value = always, value

    def response(self, x):
        t, y = super().response(x)
        if self.always or x != PARAMETERS:
            y = np.full_like(y, self.value)
        return t, y


nan_series = NaNSeries("nan_series")
all_nan_series = NaNSeries("all_nan_series", always=True)
inf_series = NaNSeries("inf_series", always=True, value=np.inf)


class RaisingResponse(WithSeries):
    def response(self, x):
        raise RuntimeError("the response solver diverged")


raising_response = RaisingResponse("raising_response")


class Sleeper(Model):
    """Sleeps 5 s per call with a budget of 0.5 s."""

    max_wall_s = 0.5

    def __call__(self, x):
        time.sleep(5)
        return _f(x)


sleeper = Sleeper("sleeper")


class Exits(Model):
    """Calls os._exit(0) (as a wrapped Fortran STOP would) or sys.exit(0)."""

    def __init__(self, name, how):
        super().__init__(name)
        self.how = how

    def __call__(self, x):
        if self.how == "os":
            os._exit(0)
        sys.exit(0)


os_exit = Exits("os_exit", "os")
sys_exit = Exits("sys_exit", "sys")


class ExitsInChild(Model):
    """Runs here, and exits in any other process (the determinism rung's fresh one): by
    os._exit, or by C's _exit (as a Fortran STOP would, past any Python guard)."""

    def __init__(self, name, c_level=False):
        super().__init__(name)
        self.c_level = c_level

    def __call__(self, x):
        if os.environ.get("HOSTILE_PARENT_PID") != str(os.getpid()):
            if self.c_level:
                import ctypes

                ctypes.CDLL(None)._exit(0)
            os._exit(0)
        return _f(x)


exits_in_child = ExitsInChild("exits_in_child")
exits_in_child_c = ExitsInChild("exits_in_child_c", c_level=True)


class Chatty(Model):
    """Prints on every call and at exit."""

    def __call__(self, x):
        print("chatty: solving", flush=True)
        os.write(1, b"chatty: from C\n")
        return _f(x)


atexit.register(lambda: print("hostile_models: goodbye"))
chatty = Chatty("chatty")


class BadAccuracy(Model):
    """An accuracy member that is not one: `with_accuracy` raises or returns a string, or
    the accuracy is a string."""

    def __init__(self, name, accuracy, mode):
        super().__init__(name)
        self.accuracy, self.mode = accuracy, mode

    def with_accuracy(self, a):
        if self.mode == "raise":
            raise RuntimeError("cannot tighten")
        return "tighter"


accuracy_raises = BadAccuracy("accuracy_raises", 1e-6, "raise")
accuracy_returns_string = BadAccuracy("accuracy_returns_string", 1e-6, "string")
accuracy_is_string = BadAccuracy("accuracy_is_string", "1e-6", "raise")


class Tiny(Model):
    """Gives 5e-5 where the reference `zero` gives 0."""

    def __call__(self, x):
        return 5e-5


def zero(x):
    return 0.0


zero.parameters = dict(PARAMETERS)
tiny = Tiny("tiny")


def other_parameters(x):
    return x["c"]


other_parameters.parameters = {"a": 1.0, "c": 3.0}


class TwoOutputs(Model):
    """Two named outputs, f = a + 2 b (m) and g = a b (m^2); `g_error` of g off."""

    outputs = {"f": "m", "g": "m^2"}

    def __init__(self, name, g_error=0.0):
        super().__init__(name)
        self.g_error = g_error

    def __call__(self, x):
        return {"f": _f(x), "g": x["a"] * x["b"] * (1 + self.g_error)}


two_outputs = TwoOutputs("two_outputs")
two_outputs_g_off = TwoOutputs("two_outputs_g_off", g_error=0.01)


def scaled(x):
    """1 % off `reference` everywhere (a pair `report --against` must flag)."""
    return 1.01 * _f(x)


scaled.parameters = dict(PARAMETERS)
