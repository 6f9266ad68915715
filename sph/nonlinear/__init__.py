"""The nonlinear heat equation rho C(T) T_t = div(k(T) grad T) + s on particles at rest,
phase change and radiation walls.

A pairwise operator's weight is the pair's conductivity times a geometric part,
w_ij = k_ij g_ij / (rho_i C_i), so the geometry is assembled once
(``sph.discretise.system.pair_geometry``) and only k_ij and rho C are recomputed at each
evaluation of du/dt = F(T) (``operator.NonlinearOperator``); ``run.run_nonlinear`` steps it
explicitly or by Newton's method, or solves its steady state by Newton's method. A
radiation wall's ghosts, and a flux or convective wall's with a conductivity of T, solve
their wall's flux balance at each evaluation (``walls``). A
phase change steps the volumetric enthalpy H with T = T(H) (``enthalpy``, ``phase``)
(docs/nonlinear-conduction.md).
"""
