"""The reproduction's mode, resolved once: quick or full, and what that means for N and the seeds."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ReproInputError, require_count
from ..examples import NAMES, ExampleConfig, config

#: seeds behind the figures of each example, (quick, full); without interaction one run of the
#: paper's size is the paper's figure
FIGURE_SEEDS = {"brockett": (1, 2), "so3": (1, 2), "brockett-interacting": (3, 10), "sphere-interacting": (3, 10)}


@dataclass(frozen=True)
class Mode:
    """How large a reproduction is.

    ``full`` runs the paper's N with 10 seeds for the numbers; quick keeps every model parameter
    and shrinks N and the seed counts (:func:`repro.examples.config`).  ``agents`` replaces every
    example's N and ``seeds`` every seed count (a smoke test of the pipeline; such outputs are
    never reference data).
    """

    full: bool = False
    agents: int | None = None
    seeds: int | None = None

    def __post_init__(self) -> None:
        if self.agents is not None:
            require_count("--agents", self.agents, minimum=10)
        if self.seeds is not None:
            require_count("--seeds", self.seeds, minimum=1)

    @property
    def quick(self) -> bool:
        return not self.full

    @property
    def name(self) -> str:
        """``quick`` or ``full``, with ``/agents=N`` when N is replaced."""
        base = "full" if self.full else "quick"
        if self.agents is not None:
            base += f"/agents={self.agents}"
        if self.seeds is not None:
            base += f"/seeds={self.seeds}"
        return base

    @property
    def slug(self) -> str:
        """The mode as a file-name part (``quick``, ``full``, ``quick-agents10-seeds1``)."""
        return self.name.replace("/", "-").replace("=", "")

    @property
    def reference(self) -> bool:
        """Whether this mode's outputs may become the reference data of data/."""
        return self.agents is None and self.seeds is None

    def config(self, name: str) -> ExampleConfig:
        """The configuration of example ``name`` in this mode."""
        cfg = config(name, quick=self.quick)
        return cfg if self.agents is None else cfg.with_(n_agents=self.agents)

    def figure_seeds(self, name: str) -> int:
        return self.seeds or FIGURE_SEEDS[name][1 if self.full else 0]

    @property
    def number_seeds(self) -> int:
        """Seeds of each setting of the numbers table."""
        return self.seeds or (10 if self.full else 3)

    @property
    def study_seeds(self) -> int:
        """Seeds of each value of a parameter study (quick: one, over six values of each parameter)."""
        return self.seeds or (3 if self.full else 1)

    def to_dict(self) -> dict:
        return {"mode": self.name, "full": self.full, "agents": self.agents, "seeds": self.seeds}

    @classmethod
    def from_name(cls, name: str) -> "Mode":
        """The mode a manifest or a provenance record names (``quick``, ``full``, ``quick/agents=N/seeds=K``)."""
        base, *rest = str(name).split("/")
        given: dict[str, int] = {}
        try:
            for part in rest:
                k, v = part.split("=", 1)
                if k not in ("agents", "seeds") or k in given:
                    raise ValueError(part)
                given[k] = int(v)
        except ValueError:
            base = ""
        if base not in ("quick", "full"):
            raise ReproInputError(f"unknown reproduction mode {name!r}; expected quick, full, or "
                                  "quick/agents=N/seeds=K")
        return cls(full=base == "full", **given)


__all__ = ["Mode", "FIGURE_SEEDS", "NAMES"]
