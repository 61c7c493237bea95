"""Model factory: every ROM of a case by name, as a :class:`gmm.rom.PolyRom`.

========  ===================================================================================
LINEAR    the linear modal model (:func:`gmm.linear.linear_rom`)
LAGRANGE  the energy-consistent Lagrangian model with the junction shift (:mod:`gmm.lagrange`)
CNDM      the paper's (39) with the terms of the nonlinear boundary and matching conditions
INDM      the paper's (39) without them (both from :func:`gmm.paperform.paper_rom`; the T only)
========  ===================================================================================

and one variant the studies compare (:data:`STUDY_MODELS`): ``CNDM+shift``, the CNDM with the
junction shift (22) of the Lagrangian model added (this project's addition).

LAGRANGE has the truncation order of the case's ``[rom] order`` (3, or 5: :mod:`gmm.lagrange`,
``order`` overrides it); the other models have one order each.

``terms`` keeps the quadratic and/or cubic nonlinear terms (Figs. 10-12,
:meth:`gmm.rom.PolyRom.restrict`). Damping is the case's: (13) with its c, or none.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from validate.case import MODELS, Case

from .kinematic import kinematic_rom
from .lagrange import lagrange_rom
from .linear import linear_rom
from .modes import modes_from_case
from .paperform import paper_rom
from .rom import PolyRom

#: every ROM :func:`build_rom` builds: the compared models and the studies' variant
STUDY_MODELS = MODELS + ("CNDM+shift",)
TERMS = ("both", "quadratic", "cubic")

_CACHE: dict[tuple, PolyRom] = {}


class NotApplicable(ValueError):
    """A model that does not apply to the case's structure (CNDM / INDM beyond the T)."""


def check_forces(case: Case, model: str, order) -> None:
    """NotApplicable where a ROM cannot take the case's point forces: the paper form (39) is
    written for base motion; the exact kinematics has no point loads (as it has no point masses).
    LINEAR and LAGRANGE take forces of any phase (two forcing channels, F cos and F sin)."""
    if not case.force_driven:
        return
    if model not in ("LINEAR", "LAGRANGE"):
        raise NotApplicable(f"model {model}: the paper form (39) is written for base motion; this case is "
                            "driven by point forces; use --model LAGRANGE or LINEAR")
    if order == "exact":
        raise NotApplicable("order 'exact': the exact-kinematics ROM takes no point forces; the polynomial "
                            "orders 3 and 5 take them")


def build_rom(case: Case, model: str, n_modes: int | None = None, terms: str = "both",
              output_shift: bool = True, order: int | None = None) -> PolyRom:
    """The ROM ``model`` (one of :data:`STUDY_MODELS`) of ``case`` with ``n_modes`` global modes
    (default ``[rom] modes``); ``output_shift`` (CNDM, INDM): the response point carries the
    junction shift u1(l1) (:func:`gmm.paperform.paper_rom`).

    Raises
    ------
    ValueError
        Unknown model or terms.
    NotApplicable
        CNDM, INDM or CNDM+shift for a structure other than the paper's T; ``terms`` other than
        "both" with the exact kinematics (``order="exact"``), which has no polynomial terms.
    """
    canonical = {m.upper(): m for m in STUDY_MODELS}
    if model.upper() not in canonical:
        raise ValueError(f"model {model!r}; expected one of {', '.join(STUDY_MODELS)}")
    model = canonical[model.upper()]
    if terms not in TERMS:
        raise ValueError(f"terms {terms!r}; expected one of {', '.join(TERMS)}")
    rom_settings = getattr(case, "rom", None)
    n = n_modes or (rom_settings.modes if rom_settings is not None else 4)
    if order is None:
        order = rom_settings.order if rom_settings is not None else 3
    if order not in (3, 5, "exact"):
        raise ValueError(f"order {order!r}; expected 3, 5 or 'exact'")
    if model != "LAGRANGE":
        order = 3 if model != "LINEAR" else 1
    if order == "exact" and terms != "both":
        raise NotApplicable(f"terms {terms!r} with order 'exact': the exact-kinematics ROM has no quadratic and "
                            "cubic terms to keep apart; the polynomial ROMs take terms (CNDM, INDM, LAGRANGE of "
                            "order 3 or 5)")
    key = (case.hash(), model, n, terms, output_shift, order)
    if key in _CACHE:
        return _CACHE[key]
    check_forces(case, model, order)
    modes = modes_from_case(case, n)
    c = case.damping.c
    if model == "LINEAR":
        rom = linear_rom(modes, c, case)
    elif model == "LAGRANGE":
        if order == "exact":
            st = modes.structure
            if np.any(np.asarray(st.m_end)) or np.any(np.asarray(st.J_end)):
                raise NotApplicable("order 'exact': the exact-kinematics ROM has no point masses; the "
                                    "polynomial orders 3 and 5 take them")
            rom = kinematic_rom(modes, case, c=c)
        else:
            rom = lagrange_rom(modes, case, c=c, order=order)
    else:
        if not modes.structure.tee:
            raise NotApplicable(f"model {model}: the paper form (39) is written for the T of chen2022 (one "
                                "clamped beam carrying two beams at -90 and +90 deg, no point masses) and "
                                "does not apply to this structure; use --model LAGRANGE or LINEAR")
        st = modes.structure
        off = (st.along_deg - st.theta_deg[0] + 180.0) % 360.0 - 180.0
        if abs(off) > 1e-9:
            raise NotApplicable(f"model {model}: the paper form (39) is written for base motion along the clamped "
                                f"beam ({st.theta_deg[0]:g} deg); this case's is at {st.along_deg:g} deg; use "
                                "--model LAGRANGE or LINEAR")
        if model == "CNDM+shift":
            rom = paper_rom(modes, case, "CNDM", junction_shift=True, c=c)
        else:
            rom = paper_rom(modes, case, model, output_shift=output_shift, c=c)
    if terms != "both":
        rom = rom.restrict(terms)
    info = dict(rom.info)
    info.update(case=case.name, case_hash=case.hash(), model=model, terms=terms, c=c, order=order)
    rom = replace(rom, info=info)
    if len(_CACHE) > 32:
        _CACHE.clear()
    _CACHE[key] = rom
    return rom
