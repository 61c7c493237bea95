"""Case files: one TOML description of a structure for every model (the shared layer).

A case file is read with :mod:`tomllib`, optionally modified by ``--set KEY=VALUE`` overrides, validated, and returned
as a frozen :class:`Case` in SI units. Every problem raises :class:`CaseError` whose one-line message names the file,
the key path, the value found and what was expected.

This package is part of the shared layer (with :mod:`validate.results`, :mod:`validate.signals` and
:mod:`validate.motor`): it imports neither :mod:`gmm` nor :mod:`fem` nor the rest of :mod:`validate`, so both sides
build their models from the same :class:`Case` (``tests/test_architecture.py`` enforces it).

Modules (each says what it reads): :mod:`.reader` (tables, errors, overrides), :mod:`.structure`, :mod:`.settings`
(``[gmm]``, ``[rom]``, ``[fem]``), :mod:`.slewing`, :mod:`.metrics` (``[thresholds]``), :mod:`.load` (:class:`Case`).

The schema, its units and plausible ranges, and where a new table is declared: ``cases/README.md``.
"""
from .load import Case, build_case, load_case
from .metrics import ELEMENTS, METRICS, MODELS, THRESHOLD_KEYS, Metric, Thresholds
from .reader import CaseError, CaseWarning, Table, apply_overrides, content_hash, describe, parse_value
from .settings import (GMM_MAX_MODES, MIN_STEPS_PER_PERIOD, ROM_MAX_MODES, ROM_ORDERS, FemSettings, GmmSettings, RomSettings,
                       fe_resolution, fe_run_problem, window_shortfall)
from .slewing import Hub, Motor, PaperReading, Slewing, SlewingRun, Voltage
from .structure import (FORCE_RANGE, OMEGA_RANGE, W0_RANGE, level_text, Beam, Damping, Excitation, Material, Reference,
                        Response, Section, SteadyPoint, TeeRoles, tee_roles)

__all__ = [
    "ELEMENTS", "Beam", "Case", "CaseError", "CaseWarning", "Damping", "Excitation", "FemSettings", "GmmSettings",
    "Hub", "METRICS", "MODELS", "Material", "Metric", "Motor", "PaperReading", "Reference", "Response",
    "RomSettings", "FORCE_RANGE", "level_text", "Section", "Slewing", "SlewingRun", "SteadyPoint", "THRESHOLD_KEYS",
    "Table", "TeeRoles", "Thresholds", "Voltage", "apply_overrides", "build_case", "content_hash", "describe",
    "load_case", "parse_value", "tee_roles", "GMM_MAX_MODES", "ROM_MAX_MODES", "ROM_ORDERS", "MIN_STEPS_PER_PERIOD",
    "OMEGA_RANGE", "W0_RANGE", "fe_resolution", "fe_run_problem", "window_shortfall",
]
