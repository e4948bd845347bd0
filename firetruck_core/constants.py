"""Constants and option names both models share."""

G = 9.81  # m/s^2

# Kinematics of the suspension attachment points: "small-angle" is the paper's
# (D_sf = x_m - x_f - a*phi), "exact" the rigid body's (a*sin(phi), lever a*cos(phi)).
KINEMATICS = ("small-angle", "exact")

# The rear road before the wheelbase delay T_d: as written for all t (the spec's
# default; the rear tire starts pre-deflected) or zero until T_d.
REAR_ROAD = ("as-written", "zero-before-delay")

# The largest step budget (max_steps) a truck's run takes: the compiled solver counts steps
# in a 64-bit integer.
MAX_STEPS_LIMIT = 10**12

# The two truck models and the kinematics each offers (the first its default): the one
# place their names live; the engine maps them to their packages.
TRUCK_MODELS = {"analytic": KINEMATICS, "mbs": ("exact",)}
