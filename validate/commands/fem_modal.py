"""``gmmval fem-modal``: natural frequencies and mode shapes of the exudyn FE model beside the GMM."""
from __future__ import annotations

import time

import numpy as np

from fem.modal import fem_modal, frequency_budget, mesh_convergence, modal_damping
from gmm.linear import damping_matrix
from gmm.modes import modal_result, modes_from_case

from ..case import GMM_MAX_MODES, load_case
from ..cli import add_output_arguments, check_modes, print_json
from ..compare import re_pct
from ..results import mac


DESCRIPTION = ("Linearized modal analysis of the case's exudyn FE model (mesh and options from [fem] and --set): per "
               "mode omega_fem, omega_gmm, Re % FE vs GMM and the MAC of the mode shapes (transverse displacement "
               "along every beam).")


def register(p) -> None:
    p.add_argument("--modes", type=int, default=None, metavar="N",
                   help="number of modes (default: [gmm] modes of the case)")
    p.add_argument("--convergence", action="store_true",
                   help="also print the mesh-convergence table (element counts doubled until no omega "
                        "changes by more than [fem] mesh_tolerance)")
    p.add_argument("--budget", action="store_true",
                   help="also split FE - GMM per mode into discretization, axial compliance (and for beam2d "
                        "shear compliance and rotary inertia), on Richardson-extrapolated meshes")
    p.add_argument("--damping", action="store_true",
                   help="also compare the FE modal damping Phi^T D Phi with the GMM's mu_sj = c sum int "
                        "phi_is phi_ij (13) ([fem] damping_matrix: consistent or lumped)")
    add_output_arguments(p, json="print JSON instead of tables")


def _damping_table(case, n: int, gm, names) -> dict:
    """FE vs GMM modal damping (13): diagonal, and the largest difference of the whole matrix
    relative to its largest entry (FE mode signs aligned with the GMM's)."""
    fe, mu_fe = modal_damping(case, n_modes=n)
    mu = damping_matrix(modes_from_case(case, n), case.damping.c)
    sign = np.sign(np.sum(fe.shape_vector(names) * gm.shape_vector(names), axis=1))
    mu_fe = mu_fe * np.outer(sign, sign)
    rows = [{"n": r + 1, "mu_fem": float(mu_fe[r, r]), "mu_gmm": float(mu[r, r]),
             "rel_diff": float(mu_fe[r, r] / mu[r, r] - 1), "zeta_gmm": float(mu[r, r] / (2 * gm.omega[r]))}
            for r in range(n)]
    return {"damping_matrix": fe.info["damping_matrix"], "modes": rows,
            "max_rel_diff": float(np.abs(mu_fe - mu).max() / np.abs(mu).max())}


def run(args) -> int:
    case = load_case(args.case, args.overrides)
    n = args.modes if args.modes is not None else case.gmm.modes
    check_modes("--modes", n, GMM_MAX_MODES, "the GMM root finder's verified range, see [gmm] modes")
    t0 = time.perf_counter()
    fe = fem_modal(case, n_modes=n)
    gm = modal_result(case, n)
    names = tuple(b.name for b in case.beams)
    M = mac(fe.shape_vector(names), gm.shape_vector(names))
    re = re_pct(fe.omega, gm.omega, signed=True)          # the GMM the reference
    rows = [{"n": r + 1, "omega_fem": float(fe.omega[r]), "omega_gmm": float(gm.omega[r]), "re_pct": float(re[r]),
             "mac": float(M[r, r]), "mac_best_other": float(np.max(np.delete(M[r], r))) if n > 1 else 0.0}
            for r in range(n)]
    out = {"case": case.name, "mesh": fe.info, "modes": rows, "max_abs_re_pct": float(np.max(np.abs(re))),
           "min_mac": float(np.min(np.diag(M)))}
    if args.convergence:
        out["convergence"] = mesh_convergence(case, n_modes=n).to_dict(orient="records")
    if args.budget:
        b = frequency_budget(case, n_modes=n)
        b["omega_gmm"] = gm.omega
        b["re_limit_pct"] = re_pct(b["omega_limit"].to_numpy(), gm.omega, signed=True)
        out["budget"] = b.reset_index().to_dict(orient="records")
    if args.damping:
        out["damping"] = _damping_table(case, n, gm, names)
    out["seconds"] = time.perf_counter() - t0
    if args.json:
        return print_json(out, indent=2)
    info = fe.info
    mesh = ", ".join(f"{k} {v}" for k, v in case.per_user_beam(info["elements_per_beam"]).items())
    print(f"{case.name}: {n} natural frequencies of the FE model ({info['element']}: {mesh} elements, "
          f"{info['coordinates']} coordinates) beside the GMM ({out['seconds']:.1f} s)")
    factors = ", ".join(f"{k} = {info[k]:g}" for k in ("axial_stiffness_factor", "shear_stiffness_factor",
                                                        "rotary_inertia_factor") if k in info)
    print(f"options: {factors}" + (f", shear correction {info['shear_correction']:.4f}" if "shear_correction" in info else ""))
    print(f"{'n':>3} {'omega_fem':>14} {'omega_gmm':>14} {'Re %':>10} {'MAC':>10}")
    for r in rows:
        print(f"{r['n']:>3} {r['omega_fem']:>14.6f} {r['omega_gmm']:>14.6f} {r['re_pct']:>+10.5f} {r['mac']:>10.7f}")
    print(f"max |Re| = {out['max_abs_re_pct']:.5f} %, min MAC = {out['min_mac']:.7f}; "
          "Re = (omega_fem - omega_gmm) / omega_gmm x 100")
    if args.convergence:
        print("\nmesh convergence (elements per beam doubled):")
        cols = ["elements", "coordinates"] + [f"omega_{r + 1}" for r in range(n)] + ["max_change", "richardson_order"]
        print(" ".join(f"{c:>13}" for c in cols))
        for row in out["convergence"]:
            print(" ".join(f"{row[c]:>13}" if isinstance(row[c], str) else
                           (f"{row[c]:>13d}" if isinstance(row[c], (int, np.integer)) else f"{row[c]:>13.6g}")
                           for c in cols))
        print("\nobserved order of convergence per mode (log2 of the ratio of the last two changes; "
              "nan: changes at round-off):")
        ocols = [f"order_{r + 1}" for r in range(n)]
        print(f"{'elements':>13} " + " ".join(f"{c:>8}" for c in ocols) + f" {'max rel change':>15}")
        for row in out["convergence"][2:]:
            print(f"{row['elements']:>13} " + " ".join(f"{row[c]:>8.3f}" for c in ocols)
                  + f" {row['max_change']:>15.3g}")
    if args.damping:
        dmp = out["damping"]
        print(f"\nmodal damping (13), FE ({dmp['damping_matrix']}) vs GMM mu_jj = c sum int phi_j^2 (1/s):")
        print(f"{'n':>3} {'mu_fem':>12} {'mu_gmm':>12} {'rel diff':>11} {'zeta_gmm':>10}")
        for r in dmp["modes"]:
            print(f"{r['n']:>3} {r['mu_fem']:>12.6g} {r['mu_gmm']:>12.6g} {r['rel_diff']:>+11.3e} {r['zeta_gmm']:>10.3g}")
        print(f"max |mu_fem - mu_gmm| / max |mu_gmm| over the whole matrix: {dmp['max_rel_diff']:.3e}")
    if args.budget:
        print("\nFE - GMM per mode, % of omega_gmm, on Richardson-extrapolated meshes "
              "(mesh = discretization of the case mesh; limit = all effects taken out):")
        parts = [c for c in ("mesh", "axial", "shear", "rotary") if c in out["budget"][0]]
        print(f"{'n':>3} {'Re mesh %':>11} " + " ".join(f"{p + ' %':>10}" for p in parts) + f" {'Re limit %':>11}")
        for row in out["budget"]:
            g = row["omega_gmm"]
            print(f"{row['mode']:>3} {100 * (row['omega_mesh'] - g) / g:>+11.6f} "
                  + " ".join(f"{100 * row[p] / g:>+10.6f}" for p in parts) + f" {row['re_limit_pct']:>+11.6f}")
    return 0
