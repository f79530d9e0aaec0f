"""Small numerical helpers shared by every layer: the least-squares log-log slope (observed orders)."""

from __future__ import annotations

import numpy as np


def loglog_slope(x, y) -> float:
    """Least-squares slope of log y against log x: the observed order p of y ~ C x^p."""
    lx, ly = np.log(np.asarray(x, dtype=np.float64)), np.log(np.asarray(y, dtype=np.float64))
    return float(np.polyfit(lx, ly, 1)[0])


__all__ = ["loglog_slope"]
