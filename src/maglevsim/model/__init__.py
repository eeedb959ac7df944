"""What is simulated: frozen data with their checks, and the published cases.

Imports only :mod:`maglevsim.errors`, :mod:`maglevsim.files` and itself (numpy; scipy where a
guideway's modes need it). ``vehicle``, ``guideway``, ``modal_data`` (user modes), ``viaduct``
(a viaduct as built, a speed profile), ``irregularity`` and ``roughness/`` (spectra, seeded
profiles), ``case`` (vehicle + guideway + settings), ``params`` (the table of every field),
``presets`` and ``vehicles`` (published cases, the vehicle library), ``ems`` and
``ems_presets`` (EMS magnets and controllers), ``plausibility``.
"""
