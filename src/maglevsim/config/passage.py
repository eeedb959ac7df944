"""The ``[passage]`` table of a case file: a viaduct as built and a speed profile.

::

    [passage]
    approach = 30.0            # m of rigid track before the first unit
    exit = 30.0                # m of rigid track after the last unit

    [[passage.units]]          # one entry per group of identical consecutive units
    count = 5                  # default 1
    span_length = 25.0         # any [guideway] key; the rest from the case's [guideway]
    start = 0.0                # optional: the entry's first support, checked to connect

    [passage.speed]            # optional: else --speed (a constant speed)
    kind = "accelerating"      # constant, accelerating, x-table, t-table
    speed = 120.0
    accel = -1.5

The table's keys and types are checked with the case file
(:class:`maglevsim.config.case.PassageTable`, a part of :class:`maglevsim.config.case.CaseFile`);
the
values by the constructors of :class:`~maglevsim.Guideway`,
:class:`~maglevsim.model.viaduct.Viaduct` and :class:`~maglevsim.model.viaduct.SpeedProfile`, their
errors located in the table (``passage.units[1].span_length``, ``passage.speed.v[2]``).
:func:`passage_from_dict` builds them; the :class:`~maglevsim.Case` itself does not hold
the passage.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from ..errors import ParameterError
from ..model.modal_data import ModalGuideway
from ..model.viaduct import UNIT_ENTRY, SpeedProfile, Viaduct
from .modal import has_modal_keys, modal_from_values

__all__ = ["passage_from_dict", "load_passage"]


def passage_from_dict(d: dict[str, Any], guideway, base_dir=None,
                      ) -> tuple[Viaduct, SpeedProfile | None]:
    """The viaduct and the speed profile (``None`` when ``[passage.speed]`` is not given) of
    the case file's ``[passage]`` table ``d`` (keys and types already checked by
    :class:`PassageTable`). Each unit entry starts from ``guideway`` (the case's). An entry
    with ``modal_data`` (or any entry of a case whose guideway has user modal data) is a unit
    of user modal data (:mod:`maglevsim.config.modal`), its file relative to ``base_dir``
    (the case file's directory).

    Raises
    ------
    ParameterError
        Located in the table (``passage.units[1].span_length``).
    """
    entries = d.get("units")
    if not entries:
        raise ParameterError("passage.units", entries if entries is not None else "<missing>",
                             "a non-empty array of tables [[passage.units]] (each a unit "
                             "or a group of identical units)")
    units: list = []
    starts: list = []
    any_start = False
    for i, entry in enumerate(entries):
        where = f"passage.units[{i}]"
        entry = dict(entry)
        count = entry.pop("count", 1)
        start = entry.pop("start", None)
        try:
            count = UNIT_ENTRY["count"].check(count)
            start = UNIT_ENTRY["start"].check(start)
            modal = has_modal_keys(entry, "") or isinstance(guideway, ModalGuideway)
            if not modal:
                g = dataclasses.replace(guideway, **entry)
        except ParameterError as exc:
            raise exc.within(where, {**entry, "count": count, "start": start}) from None
        if modal:  # user modal data (config_modal.py): its errors name where they are
            g = modal_from_values(entry, guideway, where=where, base_dir=base_dir,
                                  written=entry)
        for k in range(count):
            if k == 0 and start is not None:
                any_start = True
                starts.append(start)
            else:
                starts.append(None)
            units.append(g)
    pos = None
    if any_start:  # fill the starts not given end to end, then check them all
        pos = []
        x = starts[0] if starts[0] is not None else 0.0
        for s, g in zip(starts, units, strict=True):
            pos.append(x if s is None else s)
            x = pos[-1] + g.unit_length
    entry_of = [i for i, e in enumerate(entries) for _ in range(e.get("count", 1))]
    try:
        via = Viaduct(tuple(units), approach=d.get("approach", 0.0), exit=d.get("exit", 0.0),
                      starts=None if pos is None else tuple(pos))
    except ParameterError as exc:
        name = exc.name
        if name.startswith("starts["):
            k = int(name[7:-1])
            raise exc.at(f"passage.units[{entry_of[k]}].start") from None
        raise exc.within("passage", d) from None
    prof = None
    if d.get("speed") is not None:
        sp = dict(d["speed"])
        for key in ("x", "t", "v"):
            if key in sp:
                sp[key] = tuple(sp[key])
        try:
            prof = SpeedProfile(**sp)
        except ParameterError as exc:
            raise exc.within("passage.speed", d["speed"]) from None
    return via, prof


def load_passage(path) -> tuple[Any, Viaduct | None, SpeedProfile | None]:
    """``(case, viaduct, profile)`` of a case file; ``viaduct`` is ``None`` without a
    ``[passage]`` table, ``profile`` without ``[passage.speed]``.

    Raises
    ------
    ParameterError
        As :func:`maglevsim.config.case.load_case`, the message starting with the file's name.
    """
    import tomllib
    from pathlib import Path

    from .case import load_case

    case = load_case(path)  # the whole file's keys and types, the [passage] table's too
    doc = tomllib.loads(Path(path).read_bytes().decode("utf-8"))
    if doc.get("passage") is None:
        return case, None, None
    try:
        via, prof = passage_from_dict(doc["passage"], case.guideway, Path(path).parent)
    except ParameterError as exc:
        raise exc.in_file(path) from None
    return case, via, prof
