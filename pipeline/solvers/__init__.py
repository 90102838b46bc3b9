"""The solvers: how the model's responses are computed.

Root finders, the batched time-domain integrator and its compiled loop,
its oracles (solve_ivp, numpy RK4), shooting and Floquet multipliers, the
first-harmonic and multi-harmonic balances, pseudo-arclength and
two-parameter continuation, branch switching, orbit families and crossing
detection. They import the model and each other, never a stage, a figure
or the build.
"""
