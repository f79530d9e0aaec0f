"""Particle solvers: the reflected Stratonovich SDE (eq. SDEhol) by exact flows, the hybrid
switching diffusion (eqs. litSDE2, ch2marko) with an O(N) kernel density estimate (eq. kern),
and the lattice twin, a jump process whose law is exactly the grid model."""
