"""What an experiment measures: the position and the observer's velocity estimate.

Only ``x1`` (by the encoder) and ``xh`` (computed by the controller) are known on the
hardware, so the thesis compares runs with measurements in the projection ``xh`` against
the measured position (figures 6.1-6.5). For a sampled-data run these are the samples
``y_k`` and ``xh_k``; for a continuous run the dense output's ``x1`` and ``xh``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.layout import Layout


@dataclass(frozen=True)
class Measured:
    """The measured signals of a run: ``t`` (s), ``y`` (measured position, rad), ``x1`` (true position at
    those times, rad), ``xh`` (the estimate, rad/s) and ``how`` (``sampled`` or ``continuous``)."""

    t: np.ndarray
    y: np.ndarray
    x1: np.ndarray
    xh: np.ndarray
    how: str


def measured(t, x, layout: Layout, samples: dict | None = None) -> Measured:
    """The measured signals of a run with states ``x`` (in ``layout``) at times ``t``, or of its ``samples``
    (``t``, ``x`` in the same layout, ``y``) where the run is sampled."""
    if samples is not None:
        x1, xh = layout.columns(samples["x"], "x1", "xh")
        return Measured(np.asarray(samples["t"]), np.asarray(samples["y"]), x1, xh, "sampled")
    x1, xh = layout.columns(x, "x1", "xh")
    return Measured(np.asarray(t), x1, x1, xh, "continuous")
