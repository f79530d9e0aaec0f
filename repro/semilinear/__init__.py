"""The semilinear model of Section IV (eq. clpPDEdsicon): reactions r_i, the closed loop,
its structure-preserving splitting solver, and the non-autonomous linear system of
lem:linfbnd with the Picard map of the global-existence proof."""
