"""Planar corotational Euler-Bernoulli beam elements with their own compiled solver stack.

A third FE formulation beside exudyn's ANCF cable and Simo-Reissner beam (:mod:`fem.build`),
kept in the scikit-fem split:

- :mod:`.element`   one element: corotational kinematics, internal force, consistent tangent,
                    the constant mass and damping matrices (compiled kernels);
- :mod:`.mesh`      nodes, elements, supports and point masses of a structure (from a case or
                    given directly), the node numbering that keeps the matrices banded;
- :mod:`.assembly`  compiled assembly into banded symmetric storage and the banded Cholesky solve;
- :mod:`.static`    Newton under load or displacement control (static benchmarks);
- :mod:`.dynamics`  compiled generalized-alpha (Chung-Hulbert) time integration with Newton;
- :mod:`.modal`     modal analysis from the tangent at the reference state;
- :mod:`.fields`    nodal coordinates <-> beam fields (u, v), initial states;
- :mod:`.response`  the base-excited transient returning :class:`validate.results.ResponseResult`.
"""
