"""Defaults in one place, with where each one comes from (SI units throughout).

- ``N = 20``, ``tau_r = 0.4 s``, ``e_p = e_f = 0.95``: the paper's DEM section.
- ``f = 15 Hz``, ``a/d = 0.5``: the paper's Fig. 1.
- ``rho = 1200 kg/m^3`` and ``K1 = 2.8e5 N/m``: the authors' group's public simulation code
  (the paper gives neither).
- ``d = 0.01 m``: with this diameter a plain Walton-Braun DEM reproduces the paper's qualitative
  claims (Fig. 1 period 1, Figs. 2 and 4 irregular); with their code's ``d = 0.02 m`` it does not.
- ``g = 9.81 m/s^2``.
"""

N = 20
D = 0.01
RHO = 1200.0
K1 = 2.8e5
E_P = 0.95
E_F = 0.95
#: The smallest restitution a column may have.  Law A's unloading stiffness is ``K1/e^2``: the
#: exact integrators' closed forms lose ``e^-2`` of their precision to it (the reduced ball's
#: energy residual is 5e-11 at ``e_f = 1e-4``, 1e-7 at 3e-6, and it falls through the floor at
#: 1e-6), and Verlet's stable step shrinks with ``e``.
E_MIN = 0.01
A_OVER_D = 0.5
F = 15.0
TAU_R = 0.4
G = 9.81

CONTACT_LAWS = ("walton-braun", "bilinear")

#: Penalty onset, as a fraction of the overlap at which the centres would meet
#: (``d`` for a pair, ``r`` for the floor).  Ordinary overlaps are ~1e-3 of it.
PENALTY_ONSET = 0.2
