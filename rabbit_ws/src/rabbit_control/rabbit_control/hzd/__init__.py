"""Hybrid zero dynamics of RABBIT: Bézier virtual constraints, the zero dynamics, the
existence and stability conditions, gait design and gait files (seed, "What's Behind
Stable Walking" and "Designing a Good Walking Motion")."""
