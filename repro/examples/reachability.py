"""Is a reported count of moving agents reachable under the parameters the paper states?

A moving agent stops at rate q_1 = r_1(rho~ - y^d) = k max(y^d - rho~, 0) <= k max y^d, whatever
the other agents do.  Couple each agent's stopping events with a Poisson clock of rate
k max y^d driven by the same uniforms: the agent can only have stopped if its clock rang.  The
clocks are independent, so the number of agents that have ever stopped by time T is dominated by
Binomial(N, 1 - exp(-k max(y^d) T)), and restarts (rate q_2) only add moving agents.  Hence

    P(moving(T) <= m) <= P(Binomial(N, exp(-k max(y^d) T)) <= m).
"""

from __future__ import annotations

from dataclasses import dataclass
from math import exp, log

from scipy.stats import binom

from ..errors import require_count, require_positive_scalar


@dataclass(frozen=True)
class Reachability:
    k: float
    y_max: float
    horizon: float
    n_agents: int
    reported: int

    @property
    def survival_lower_bound(self) -> float:
        """Every agent is still moving at T with probability >= exp(-k max y^d T)."""
        return exp(-self.k * self.y_max * self.horizon)

    @property
    def expected_moving_lower_bound(self) -> float:
        return self.n_agents * self.survival_lower_bound

    @property
    def probability_of_reported_or_fewer(self) -> float:
        """Upper bound on P(moving(T) <= reported)."""
        return float(binom.cdf(self.reported, self.n_agents, self.survival_lower_bound))

    @property
    def minimal_k(self) -> float:
        """Smallest k with N exp(-k max y^d T) <= reported: necessary for the report to be typical."""
        return log(self.n_agents / self.reported) / (self.y_max * self.horizon)

    def to_dict(self) -> dict:
        return {"k": self.k, "max_yd": self.y_max, "T": self.horizon, "N": self.n_agents, "reported": self.reported,
                "P(still moving) >=": self.survival_lower_bound,
                "E[moving] >=": self.expected_moving_lower_bound,
                "P(moving <= reported) <=": self.probability_of_reported_or_fewer,
                "k needed for the report (necessary)": self.minimal_k}


def reachability(k: float, y_max: float, horizon: float, n_agents: int, reported: int) -> Reachability:
    return Reachability(require_positive_scalar("k", k), require_positive_scalar("max y^d", y_max),
                        require_positive_scalar("horizon", horizon), require_count("N", n_agents),
                        require_count("reported count", reported, minimum=0))


def brockett_as_stated(units: str = "probability") -> Reachability:
    """Example V.3: k = 500, N = 1000, T = 100 s, y^d = c 1_balls; 40 agents reported moving."""
    from ..targets import brockett_balls

    c = brockett_balls(floor=0.0).c
    scale = 1000 if units == "agents" else 1
    return reachability(500.0, c * scale, 100.0, 1000, 40)


def sphere_minimal_k(units: str = "normalized area") -> float:
    """Example V.4: the smallest k compatible with 62 of 1000 moving at 100 s (k is not given)."""
    from ..targets import sphere_caps

    c = sphere_caps().c * {"area": 1.0, "normalized area": 4 * 3.141592653589793}[units]
    return reachability(1.0, c, 100.0, 1000, 62).minimal_k
