"""The pendulum on a cart, built twice: minimal coordinates against redundant ones.

Modules (none imports the truck's packages or the engine; `mbs` does not import `ode`):

- `system`      parameters, units, record and outputs: the one shared table
- `ode`         Lagrange's equations in (x, phi), scipy RK45 at a fixed step:
                ``pendulum_cart.ode:model``
- `mbs`         two rigid bodies, a prismatic and a revolute joint, a symbolic
                user-function spring-damper, Exudyn's implicit solver (a DAE):
                ``pendulum_cart.mbs:model``; `mbs.build` shows the system step by step
- `linear`      the small-amplitude limit in closed form: the two frequencies
- `invariants`  energy and joint residuals, of either model's states
- `broken`      planted errors: ``pendulum_cart.broken:centrifugal_sign`` (ODE),
                ``pendulum_cart.broken:inertia_about_pivot`` (MBS)

Nothing is imported here, so ``import pendulum_cart.ode`` does not load Exudyn.
"""
