"""Rough guideways: irregularity spectra, seeded profiles, the frequency-domain response.

* :mod:`.spectra`: the spectra library (data file ``maglevsim/data/spectra/spectra.toml``)
  and user PSD tables: :class:`Spectrum`, :func:`get_spectrum`, :func:`list_spectra`,
  :func:`table_spectrum`, :func:`load_table`.
* :mod:`.profile`: :func:`generate_profile` (spectral representation, bit-identical for a
  seed), :func:`load_profile` (measured x, r), :func:`default_band` (ride-comfort band at v).
* :mod:`.frequency`: :func:`~.frequency.carbody_response`,
  :func:`~.frequency.carbody_acceleration_psd` (linear vehicle, rigid guideway).

Units SI throughout: x, r, lambda in m, Omega in rad/m, S(Omega) in m^2/(rad/m). numpy only
(no scipy, no numba at import).
"""

from __future__ import annotations

from .profile import Profile, default_band, generate_profile, load_profile
from .spectra import Spectrum, get_spectrum, list_spectra, load_table, table_spectrum

__all__ = ["Spectrum", "get_spectrum", "list_spectra", "table_spectrum", "load_table",
           "Profile", "generate_profile", "load_profile", "default_band"]
