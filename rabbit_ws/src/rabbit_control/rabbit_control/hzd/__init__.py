"""Hybrid zero dynamics of RABBIT: Bézier virtual constraints, the zero dynamics, the
existence and stability conditions, gait design and gait files (seed, "What's Behind
Stable Walking" and "Designing a Good Walking Motion").

    bezier         Bézier polynomials hd(s) and their derivatives
    outputs        y = h0(q) - hd(theta), theta(q) and the virtual-leg geometry
    gait           the Gait dataclass and gait files (YAML), load_gait, the library's paths
    surface        the constraint surface Z: q(theta), q'(theta), q''(theta)
    fast           per-cycle evaluators equal to bezier and surface (power basis, scalar surface state)
    zero_dynamics  I(theta), x_c(theta), u*(theta, theta_dot), F, theta_ddot on Z (seed eq. 13, 15)
    impact         delta_zero, impact invariance of Z, the end-of-step configuration (seed eq. 5, 16)
    quadrature     Chebyshev grids: V_zero, time and cost integrals
    analysis       GaitAnalysis: eq. (17), (18), fixed point, Poincaré map, figures; verify_gait
    design         the optimiser of seed eq. (20) (SLSQP) and its constraints
    library        the shipped gaits (rabbit_control/gaits) and how they are rebuilt
    plots          PNG figures (seed Figs. 12c-d, 14)
    cli            `rabbit gait design|analyze|plot|library|bench`
"""
