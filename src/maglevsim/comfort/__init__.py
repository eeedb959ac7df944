"""Ride comfort of signals: spectra, ISO 2631-1 and Sperling measures, criteria, EN 12299.

Stands alone (numpy and scipy only; nothing of the solver). Accelerations come in m/s^2, time
is the last axis.

* :mod:`.spectra`: ``psd`` (one-sided, resolution stated), third-octave band mean squares;
* :mod:`.measures`: ISO 2631-1:1997 Wk weighting, a_w and its comfort labels; Sperling's Wz;
* :mod:`.criteria`: criteria as data files citing their sources (the UTACV curve of the
  paper's Figs. 8-9 is **not** shipped: no public source of its breakpoints was found);
* :mod:`.summary`: :func:`comfort_summary`, every measure of a run's car bodies;
* :mod:`.en12299`: EN 12299's mean comfort index N_MV (simplified method), Wb and Wd.

The names of the first four are offered here too (``maglevsim.comfort.psd``).
"""

from __future__ import annotations

from .criteria import (
                       CRITERIA_DIR,
                       CRITERIA_README,
                       Criterion,
                       CriterionFileError,
                       criterion_margin,
                       list_criteria,
                       load_criterion,
)
from .measures import (
                       WK_PARAMETERS,
                       _sections_sos,
                       _wk_sections,
                       iso_comfort_band,
                       iso_comfort_labels,
                       sperling_weighting,
                       sperling_wz,
                       weighted_rms,
                       wk_filter,
                       wk_magnitude,
                       wk_response,
)
from .spectra import (
                       GRAVITY,
                       Bands,
                       Spectrum,
                       _as_signal,
                       band_mean_squares,
                       psd,
                       third_octave_bands,
)
from .summary import comfort_summary

__all__ = ["Spectrum", "psd", "Bands", "third_octave_bands", "band_mean_squares", "WK_PARAMETERS",
           "wk_response", "wk_magnitude", "wk_filter", "weighted_rms", "iso_comfort_band",
           "iso_comfort_labels", "sperling_weighting", "sperling_wz", "Criterion",
           "CriterionFileError", "load_criterion", "list_criteria", "criterion_margin",
           "comfort_summary", "CRITERIA_DIR", "CRITERIA_README", "GRAVITY",
           "_as_signal", "_sections_sos", "_wk_sections"]
