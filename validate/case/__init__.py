"""Case files: one TOML description of a structure for every model (the shared layer).

A case file is read with :mod:`tomllib`, optionally modified by ``--set KEY=VALUE`` overrides,
validated, and returned as a frozen :class:`Case` in SI units. Every problem raises
:class:`CaseError` whose one-line message names the file, the key path, the value found and
what was expected.

This package is part of the shared layer (with :mod:`validate.results`, :mod:`validate.signals`
and :mod:`validate.motor`): it imports neither :mod:`gmm` nor :mod:`fem` nor the rest of
:mod:`validate`, so both sides build their models from the same :class:`Case`
(``tests/test_architecture.py`` enforces it).

Modules: :mod:`.reader` (TOML tables, errors, overrides), :mod:`.structure` (materials,
sections, beams, topology, damping, excitation, response, reference), :mod:`.settings`
(``[gmm]``, ``[rom]``, ``[fem]``), :mod:`.slewing` (the slewing-beam tables), :mod:`.metrics`
(the metric registry and ``[thresholds]``), :mod:`.load` (:class:`Case`, :func:`load_case`).

Schema (keys in brackets are optional, defaults in parentheses)::

    [case]        name ([A-Za-z0-9_-]+), [title], [description], [source]
    [materials.<name>]  E (Pa), density (kg/m^3), [nu] (0.3)
    [sections.<name>]   shape = "rectangle", b (m, out of plane), h (m, in the bending plane)
    [[beams]]     name, length (m), material, section, start ("base" | "<beam>.end"),
                  direction_deg (angle of the beam axis from +x, counter-clockwise)
    [damping]     model = "distributed_viscous" (eq. 13) | "none", c (N s/m^2)
    [excitation]  kind = "base_displacement", along (a beam name, an angle in deg from +x or a
                  vector [x, y]), w0 (m, list), omega (rad/s, list),
                  [[excitation.points]] omega, w0, [label];
                  or kind = "force" on a held base: F (N, list; the level in place of w0),
                  [[excitation.points]] omega, F, [label], and
                  [[excitation.forces]] at ("<beam>.end" | "<beam>@<s>"), direction (deg from +x,
                  [x, y] or a beam), [amplitude] (1, the weight of F), [phase] (0 deg);
                  [excitation.period_doubling] omega, w0 (or F), w0_range (or F_range),
                  [omega_range] (the sweep): the period-2 study of a 2:1 internal resonance
    [response]    beam, point = "end", component = "transverse"
    [reference]   source, [frequencies_gmm], [frequencies_fem] (rad/s), [notes],
                  [steady_state] table of named paper figures
    [gmm]         modes (8), scan_points_per_root (64), quadrature_points (24), panels (4)
    [rom]         see :class:`RomSettings` (ROM dynamics, sweeps)
    [fem]         see :class:`FemSettings`
    [thresholds]  keys of :data:`METRICS`
    [[masses]]    at ("<beam>.end"), mass (kg), [rotary_inertia] (0 kg m^2): :mod:`.topology`

Slewing cases (all four tables or none, one beam with start = "hub")::

    [hub]         inertia (I_shaft, kg m^2), [radius] (0 m), [gear_ratios] ([1])
    [motor]       resistance, inductance, torque_constant, back_emf_constant, rotor_inertia,
                  [viscous_friction] (0), see :class:`Motor`
    [voltage]     kind = "trapezoid": u_max, [delay] (0), ramp_up, [hold] (0), ramp_down (s);
                  kind = "piecewise_linear": times, values (0 V at both ends)
    [slewing]     [beam], [rom_rtol], [fem_spectral_radius], [fem_newton_tolerance], [null_check];
                  [slewing.full] t_end, [output_step], [rom_modes], [fem_elements], [fem_step];
                  [slewing.fast] the same keys (defaults: those of full); [slewing.paper] see
                  :class:`PaperReading`
    [assumptions] one labeled string per value the source leaves open (any case)

Plausible ranges (inclusive; a value outside is a one-line error naming the range, see
:mod:`.structure` and :mod:`.settings`): every number is finite; E 1e5..1e13 Pa (soft elastomers
to beyond diamond), density 1..1e5 kg/m^3 (foams to beyond osmium), section b and h 1e-6..10 m,
beam length 1e-6..100 m, at most 1000 ``[[beams]]``, direction_deg -360..360, damping c 0..1e6 N s/m^2, excitation omega
(and ``--omega``) 1e-3..1e6 rad/s, w0 (and ``--w0``) 1e-9..1 m, a force level F 1e-9..1e3 N, ``[fem]`` time_step 1e-7..0.01 s
and t_max (and ``--t-max``) 1e-3..1e5 s; ``[gmm] modes`` 1..100 (the root finder's verified range:
cosh(beta l) overflows beyond ~222 modes for the least favourable structure), ``[rom] modes``
1..8; integer resolutions have ceilings (``[rom] steps_per_period`` <= 65536, settle periods
<= 1e5, ``[gmm] scan_points_per_root`` <= 4096, ``quadrature_points`` <= 128, ``panels`` <= 256,
``[fem] elements_per_beam`` <= 10000, ``steady_periods`` <= 10000); slewing drives: hub inertia
1e-9..1e6 kg m^2, radius 0..100 m, gear ratios 1e-3..1e4, motor resistance 1e-6..1e6 ohm,
inductance 1e-9..10 H, torque and back-emf constants 1e-6..1e3, voltages -1e4..1e4 V, voltage
times 0..1e4 s, run t_end 1e-3..1e4 s. A beam with length / h < 10
is accepted with a one-line warning (Euler-Bernoulli theory neglects shear and rotary inertia), and
so is a material whose bar wave speed sqrt(E / density) is outside the 10..20000 m/s of solids,
the warning naming the likely unit slip (E in MPa, density in g/cm^3: :func:`.structure.unit_slip`).
An FE transient needs an excitation period of at least 20 time steps, else it is refused before
it starts (:func:`fe_run_problem`); a run shorter than its steady window (``steady_periods``
periods) is reported as not settled, never with a number beside NaN; fewer than 100 steps per
period or 6 elements per bending wavelength is a warning (:func:`fe_resolution`). ``[case] name``
is ``[A-Za-z0-9_-]+``, at most 100 characters: it names ``<out>/<name>/``.

Every table any part of the project reads is declared here, so that an unknown key anywhere is
an error; a new section gets a frozen dataclass and a reader in the module of its concern.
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
