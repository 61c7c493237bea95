"""The FE side: exudyn models of a tree of beams and the project's corotational element."""


class FemSolveError(RuntimeError):
    """The FE time integration failed (Newton did not converge, or the state became non-finite)."""
