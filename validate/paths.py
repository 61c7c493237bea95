"""Where a command may write, checked before anything is computed: the one place an output path is made.

- An output folder is ``<out>/<case name>/`` (:func:`case_dir`, the name checked where the path is
  made, however the :class:`Case` was built) and nowhere else.
- A folder already there is replaced only if gmmval wrote it as the same kind of output (its
  :data:`MANIFEST`, :func:`write_manifest`, checked by :func:`output_dir`).
- ``--out`` (:func:`check_out`) and every output file (:func:`check_file`) are probed with a
  temporary entry of the writer's name: a file in the way, a read-only folder or a name too long is
  one line, exit 2, before minutes of computing. Files are written whole or not at all (:func:`write_file`).
"""
from __future__ import annotations

import json
import os
import stat
import tempfile
from pathlib import Path
from typing import Callable

from .case import CaseError
from .case.load import NAME_PATTERN
from .errors import UserError

#: the file in every output folder that says gmmval wrote it (and which command)
MANIFEST = "gmmval-output.json"
#: the output folders' kinds (the command that writes each) and which folders each may replace or
#: write into: a notebook lives in the report's folder
REPLACES = {"report": ("report", "notebook"), "notebook": ("report", "notebook"), "fe-frc": ("fe-frc",)}


def case_dir(out: str | Path, name: str) -> Path:
    """``<out>/<name>``, after checking that ``name`` is one plain path component of
    ``[A-Za-z0-9_-]`` (else :class:`CaseError`)."""
    if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
        raise CaseError(f"case.name: found {name!r}; expected a plain name of letters, digits, '_' or '-' "
                        "(it names the output directory <out>/<name>/)")
    out = Path(out)
    final = out / name
    if final.resolve().parent != out.resolve():
        raise CaseError(f"case.name: {name!r} leaves the output directory {str(out)!r}; expected a plain name")
    return final


def page_name(case_name: str) -> str:
    """The folder name of a case's ``gmmval fe-frc`` page, beside its report: ``<case>_fe_frc``."""
    return f"{case_name}_fe_frc"


def check_out(out: str | Path) -> Path:
    """The output directory ``out``, made if missing and probed with a temporary folder; else
    :class:`UserError` (empty, a file, under a file, not makeable or not writable)."""
    if str(out).strip() == "":
        raise UserError("--out '': expected a directory name (e.g. --out reports; --out . for the working directory)")
    path = Path(out)
    try:
        path.mkdir(parents=True, exist_ok=True)
        os.rmdir(tempfile.mkdtemp(prefix=".gmmval-probe-", dir=path))
    except (FileExistsError, NotADirectoryError):
        above = _file_above(path)
        where = "is a file" if above == str(path) else f"is under a file ({above})"
        raise UserError(f"--out {out}: {where}; expected a directory") from None
    except OSError as exc:
        raise UserError(f"--out {out}: cannot be made or written ({exc.strerror}); expected a writable "
                        "directory") from None
    return path


def output_dir(out: str | Path, name: str, kind: str) -> Path:
    """``<out>/<name>/`` for an output folder of ``kind``, checked before anything is computed
    (:func:`check_out`, :func:`case_dir`, the temporary folder beside it, :func:`foreign`); else
    :class:`UserError`, and nothing is touched."""
    final = case_dir(out, name)
    base = check_out(out)
    try:
        os.rmdir(tempfile.mkdtemp(prefix=f".{name}.tmp-{os.getpid()}-", dir=base))
    except OSError as exc:
        raise UserError(f"{final}: cannot write the output folder beside it ({exc.strerror}); expected a "
                        "shorter case name or another --out") from None
    why = foreign(final, kind)
    if why:
        raise UserError(f"{final}: {why}; refusing to replace it (expected no such folder, or one written by "
                        f"gmmval {kind}: move it, or choose another --out)")
    return final


def foreign(folder: Path, kind: str) -> str | None:
    """Why ``folder`` is not one that ``kind`` may replace or write into, None if it is (absent,
    or a folder with a :data:`MANIFEST` of a kind in :data:`REPLACES`)."""
    try:
        mode = os.lstat(folder).st_mode
    except FileNotFoundError:
        return None
    if stat.S_ISLNK(mode):
        return "is a symbolic link, not a folder gmmval wrote"
    if not stat.S_ISDIR(mode):
        return "is a file, not a folder gmmval wrote"
    mark = read_manifest(folder)
    if mark is None:
        return f"is a folder gmmval did not write (no {MANIFEST} in it)"
    if mark.get("kind") not in REPLACES[kind]:
        return f"is the output of gmmval {mark.get('kind')}, not of gmmval {kind}"
    return None


def read_manifest(folder: Path) -> dict | None:
    """The :data:`MANIFEST` of ``folder`` if it is one gmmval wrote, else None."""
    try:
        mark = json.loads((Path(folder) / MANIFEST).read_text())
    except (OSError, ValueError):
        return None
    return mark if isinstance(mark, dict) and mark.get("written_by") == "gmmval" else None


def write_manifest(folder: Path, kind: str, name: str) -> Path:
    """Mark ``folder`` as gmmval's output of ``kind`` for case ``name`` (no date or version: a
    regenerated committed report stays byte for byte the same)."""
    if kind not in REPLACES:
        raise ValueError(f"kind {kind!r}: expected one of {tuple(REPLACES)}")
    text = json.dumps({"written_by": "gmmval", "kind": kind, "case": name}, indent=1) + "\n"
    return write_file(Path(folder) / MANIFEST, lambda f: f.write(text))


def check_file(path: str | Path | None, option: str) -> Path | None:
    """An output file ``path`` of ``option`` (``--csv``; None: not given), checked before computing:
    a name, not a folder, in an existing folder where :func:`write_file`'s temporary file can be made."""
    if path is None:
        return None
    if str(path).strip() == "":
        raise UserError(f"{option} '': expected a file name")
    target = Path(path)
    if _is_dir(target):
        raise UserError(f"{option} {path}: is a directory; expected a file name")
    parent, above = target.parent, _file_above(target.parent)
    if above:
        raise UserError(f"{option} {path}: is under a file ({above}); expected a file in an existing directory")
    if not _is_dir(parent):
        raise UserError(f"{option} {path}: the directory {str(parent)!r} does not exist; expected a file in an "
                        "existing directory")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=parent)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise UserError(f"{option} {path}: cannot be written ({exc.strerror}); expected a file in a writable "
                        "directory with a name the file system takes") from None
    return target


def write_file(path: str | Path, write: Callable, newline: str | None = None) -> Path:
    """Write a text file whole or not at all: ``write(handle)`` fills a temporary file beside
    ``path`` (``.<name>.<random>.tmp``, the name :func:`check_file` probed), which is then renamed
    into place; on any error or interrupt the temporary file is removed."""
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline=newline) as fh:
            write(fh)
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def _file_above(path: Path) -> str | None:
    """The nearest ancestor of ``path`` (or itself) that exists and is not a directory."""
    for p in [path, *path.parents]:
        try:
            mode = os.stat(p).st_mode
        except OSError:
            continue
        return None if stat.S_ISDIR(mode) else str(p)
    return None


def _is_dir(path: Path) -> bool:
    """``path.is_dir()``, False also for a name the file system refuses (too long)."""
    try:
        return stat.S_ISDIR(os.stat(path).st_mode)
    except OSError:
        return False
