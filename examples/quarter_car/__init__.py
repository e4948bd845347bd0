"""A nonlinear quarter car, built twice: a worked model pair to read in one sitting.

Modules (none imports the truck's packages; `mbs` does not import `ode`):

- `system`  parameters, units, road, output, record and RMS: the one shared table
- `ode`     the hand-written 2-DOF ODE (scipy DOP853): ``quarter_car.ode:model``
- `mbs`     the same car in Exudyn (RK44, its own force laws): ``quarter_car.mbs:model``
- `linear`  the linear limit s = d = 1 in closed form (steady state on the sine road)
- `broken`  the MBS with a planted 2 % sprung-mass error: ``quarter_car.broken:heavy_body``

Nothing is imported here, so ``import quarter_car.ode`` does not load Exudyn.
"""
