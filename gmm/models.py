"""Model factory: every ROM of a case by name, as a :class:`gmm.rom.PolyRom`.

========  ===================================================================================
LINEAR    the linear modal model (:func:`gmm.linear.linear_rom`)
LAGRANGE  the energy-consistent Lagrangian model with the junction shift (:mod:`gmm.lagrange`)
CNDM      the paper's (39) with the terms of the nonlinear boundary and matching conditions
INDM      the paper's (39) without them (both from :func:`gmm.paperform.paper_rom`; the T only)
========  ===================================================================================

``terms`` keeps the quadratic and/or cubic nonlinear terms (Figs. 10-12,
:meth:`gmm.rom.PolyRom.restrict`). Damping is the case's: (13) with its c, or none.
"""
from __future__ import annotations

import importlib

from validate.case import Case

from .modes import modes_from_case
from .rom import PolyRom

MODELS = ("LINEAR", "LAGRANGE", "CNDM", "INDM")
TERMS = ("both", "quadratic", "cubic")

_CACHE: dict[tuple, PolyRom] = {}


class NotApplicable(NotImplementedError):
    """A model that does not apply to the case's structure (CNDM / INDM beyond the T)."""


def damping_c(case: Case) -> float:
    """The distributed viscous coefficient c of (13) the case prescribes (0 for model "none")."""
    return 0.0 if case.damping.model == "none" else case.damping.c


def _paper_rom(modes, case: Case, variant: str) -> PolyRom:
    try:
        paperform = importlib.import_module("gmm.paperform")
    except ModuleNotFoundError as exc:
        if exc.name != "gmm.paperform":
            raise
        raise NotImplementedError(f"model {variant}: the paper-form ROM (gmm/paperform.py) is not "
                                  "available yet; use --model LAGRANGE or LINEAR") from None
    return paperform.paper_rom(modes, case, variant=variant)


def build_rom(case: Case, model: str, n_modes: int | None = None, terms: str = "both") -> PolyRom:
    """The ROM ``model`` of ``case`` with ``n_modes`` global modes (default ``[rom] modes``).

    Raises
    ------
    ValueError
        Unknown model or terms.
    NotImplementedError
        CNDM / INDM while :mod:`gmm.paperform` does not exist.
    NotApplicable
        CNDM / INDM for a structure other than the paper's T.
    """
    model = model.upper()
    if model not in MODELS:
        raise ValueError(f"model {model!r}; expected one of {', '.join(MODELS)}")
    if terms not in TERMS:
        raise ValueError(f"terms {terms!r}; expected one of {', '.join(TERMS)}")
    rom_settings = getattr(case, "rom", None)
    n = n_modes or (rom_settings.modes if rom_settings is not None else 4)
    key = (case.hash(), model, n, terms)
    if key in _CACHE:
        return _CACHE[key]
    modes = modes_from_case(case, n)
    c = damping_c(case)
    if model == "LINEAR":
        from .linear import linear_rom

        rom = linear_rom(modes, c)
    elif model == "LAGRANGE":
        from .lagrange import lagrange_rom

        rom = lagrange_rom(modes, case, c=c)
    else:
        if not modes.structure.tee:
            raise NotApplicable(f"model {model}: the paper form (39) is written for the T of chen2022 (one "
                                "clamped beam carrying two beams at -90 and +90 deg, no point masses) and "
                                "does not apply to this structure; use --model LAGRANGE or LINEAR")
        rom = _paper_rom(modes, case, model)
    if terms != "both":
        rom = rom.restrict(terms)
    info = dict(rom.info)
    info.update(case=case.name, case_hash=case.hash(), model=model, terms=terms, c=c)
    from dataclasses import replace

    rom = replace(rom, info=info)
    if len(_CACHE) > 32:
        _CACHE.clear()
    _CACHE[key] = rom
    return rom
