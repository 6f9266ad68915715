"""The nonlinear heat equation rho C(T) T_t = div(k(T) grad T) + s on particles at rest.

A pairwise operator's weight is the pair's conductivity times a geometric part,
w_ij = k_ij g_ij / (rho_i C_i), so the geometry is assembled once
(``sph.discretise.system.pair_geometry``) and only k_ij and rho C are recomputed at each
evaluation of du/dt = F(T) (``operator.NonlinearOperator``); ``run.run_nonlinear`` steps it
explicitly or by Newton's method, or solves its steady state by Newton's method
(docs/nonlinear-conduction.md).
"""
