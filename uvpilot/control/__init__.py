"""Control laws: heading and speed tracking now; LMI synthesis, QP compensation and FTC laws later.

Argument order, the one every controller family follows (and the estimators of
:mod:`uvpilot.fdd`): a ``step`` that takes a time step takes it first, then what is
measured, then what is asked for, ``step(dt_s, measurement, reference, ...)``, as in
``TrackingController.step(dt_s, nav, ref)``, ``HeadingLaw.step(dt_s, psi_rad, r_rad_s,
psi_d_rad)`` and ``QuadInnerController.step(dt_s, state, reference)``.
"""
