"""The controllers and what they measure.

:mod:`~stewart_pin.control.sensing` (leg lengths, leg rates and the contact wrench, with their
noise) -> :mod:`~stewart_pin.control.laws` (the law interface, the impedance model of Eq. 4,
Eq. 9 and Eq. 10), :mod:`~stewart_pin.control.varying_stiffness` (Eq. 11-14),
:mod:`~stewart_pin.control.pose_estimation` (Eq. 9 on forward kinematics),
:mod:`~stewart_pin.control.integral` (the integral baseline: Eq. 10 with integral action on
Eq. 11's error) ->
:mod:`~stewart_pin.control.registry` (every law registered once: name, label, class, builder;
what it builds from, the believed model and Eq. 3's linearization, made once per parameter
set by :mod:`~stewart_pin.control.believed`); :mod:`~stewart_pin.control.plugin` (a law of
one's own: the protocol, its loader and the adapter that enters it in the registry).
"""
