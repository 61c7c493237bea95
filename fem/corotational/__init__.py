"""Planar corotational Euler-Bernoulli beam elements with their own compiled solver stack.

A third FE formulation beside exudyn's ANCF cable and Simo-Reissner beam (:mod:`fem.build`),
kept in the scikit-fem split:

- :mod:`.element`   one element: corotational kinematics, internal force, consistent tangent,
                    the constant mass and damping matrices (compiled kernels);
- :mod:`.mesh`      nodes, elements, supports and point masses of a structure (from a case or
                    given directly), the node numbering that keeps the matrices banded;
- :mod:`.assembly`  compiled assembly into banded symmetric storage and the banded Cholesky solve;
- :mod:`.model`     the mesh and constant matrices of a case's planar tree of beams;
- :mod:`.static`    Newton under load, displacement or arc-length control (static benchmarks);
- :mod:`.dynamics`  the compiled generalized-alpha time integration with Newton (tree and hub);
- :mod:`.modal`     modal analysis from the tangent at the reference state;
- :mod:`.hb`        harmonic balance of the model, with Hill's stability (:mod:`.blocklu`: its
                    Jacobian's block LU along the node tree);
- :mod:`.fields`    nodal coordinates <-> beam fields (u, v), initial states;
- :mod:`.response`  the base-excited transient returning :class:`validate.results.ResponseResult`.
- :mod:`.hub`       the slewing beam on a DC-motor-driven hub (its own mass, hub and motor on
                    the integrator of :mod:`.dynamics`) returning :class:`validate.results.SlewingResponse`.
"""

import hashlib
from pathlib import Path


def _drop_stale_kernel_cache() -> None:
    """numba's ``cache=True`` recompiles a function when *its own* file changes, not when a
    function it calls from another file does (element -> assembly -> dynamics), and would keep
    running the old element inside a cached integrator. So a digest of all kernel sources is
    kept beside the cache, and the package's cache files are dropped when it changes."""
    here = Path(__file__).resolve().parent
    digest = hashlib.sha256(b"".join((here / f).read_bytes()
                                     for f in ("element.py", "assembly.py", "dynamics.py", "hub.py", "hb.py"))).hexdigest()
    cache = here / "__pycache__"
    stamp = cache / "kernels.sha256"
    try:
        if stamp.read_text() == digest:
            return
    except OSError:
        pass
    try:
        for p in cache.glob("*.nb[ic]"):
            p.unlink()
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:            # a read-only install: nothing to refresh
        pass


_drop_stale_kernel_cache()
