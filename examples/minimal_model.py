"""A minimal model of yours: a projectile on flat ground (closed form, no drag)."""
import math


class Projectile:
    parameters = {"v0": 20.0, "angle": 0.6, "g": 9.81}  # name -> nominal value
    units = {"v0": "m/s", "angle": "rad", "g": "m/s²"}
    outputs = {"range": "m", "apex": "m", "flight_time": "s"}  # the first is the default

    def __call__(self, point):
        v0, angle, g = point["v0"], point["angle"], point["g"]
        t = 2 * v0 * math.sin(angle) / g
        return {"range": v0 * math.cos(angle) * t,
                "apex": (v0 * math.sin(angle)) ** 2 / (2 * g), "flight_time": t}


model = Projectile()
