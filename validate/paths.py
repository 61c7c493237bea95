"""Where a command may write: ``<out>/<case name>/`` and nowhere else.

The case name becomes a path component of every report and notebook. The case reader already
restricts it to ``[A-Za-z0-9_-]+`` (:data:`validate.case.load.NAME_PATTERN`); :func:`case_dir`
checks it again where the path is made, so a :class:`Case` built any other way (tests,
``dataclasses.replace``) can never make a command write outside ``out`` or swap out ``out``
itself.
"""
from __future__ import annotations

from pathlib import Path

from .case import CaseError
from .case.load import NAME_PATTERN


def case_dir(out: str | Path, name: str) -> Path:
    """``<out>/<name>``, after checking that ``name`` is one plain path component.

    Raises
    ------
    CaseError
        If ``name`` is empty, contains a separator or ``..``, is absolute, or has any character
        outside ``[A-Za-z0-9_-]``.
    """
    if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
        raise CaseError(f"case.name: found {name!r}; expected a plain name of letters, digits, '_' or '-' "
                        "(it names the output directory <out>/<name>/)")
    out = Path(out)
    final = out / name
    # belt and braces: the resolved directory is a direct child of the resolved output directory
    if final.resolve().parent != out.resolve():
        raise CaseError(f"case.name: {name!r} leaves the output directory {str(out)!r}; expected a plain name")
    return final
