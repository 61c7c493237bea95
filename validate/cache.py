"""Results on disk, keyed by what produced them.

A cache entry is one computed result (anything with ``to_dict``/``from_dict``) stored under the SHA-256 of its key: the
case's :func:`model_hash`, the kind of result, the model, the solver settings and the :func:`code_version`. Change any
of them and the entry is not found; an unchanged case, or a changed threshold, recomputes nothing.

File format (``<root>/<kind>/<digest>.entry``)::
    {"format": 1, "key": {...}, "sha256": "<hex of the body>", "bytes": n}\\n
    <body: gzip-compressed JSON of result.to_dict()>

An entry is written to a temporary file and renamed into place; one that is truncated, altered,
does not match its key or fails ``from_dict`` is *corrupt*: reported, deleted and recomputed.
"""
from __future__ import annotations

import ast
import functools
import gzip
import hashlib
import json
import os
import re
import stat
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, TypeVar

import validate                 # validate.__version__ read when a key is made, not at import

from .case import content_hash
from .errors import UserError

FORMAT = 1
#: the name of a kind of result, its folder under the root: a plain lower-case name, told apart
#: from other files a user keeps beside the kinds (r.json)
KIND_PATTERN = re.compile(r"[a-z][a-z0-9_]*")
#: environment variable naming the cache directory (overridden by an explicit ``root``)
ENV = "GMMVAL_CACHE"
DEFAULT_DIR = ".gmmval-cache"

T = TypeVar("T")


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=_json_default)


def _json_default(obj: Any):
    """numpy scalars/arrays and tuples in keys and settings, written as plain JSON."""
    if hasattr(obj, "tolist"):
        return obj.tolist()
    return sorted(obj) if isinstance(obj, (set, frozenset)) else str(obj)


def encode(result) -> dict:
    """The payload of a result as the cache stores it: ``result.to_dict()`` as canonical JSON reads back
    (:func:`plain`). A computed result is handed back decoded from this: a fresh and a cached run are identical."""
    return plain(result.to_dict())


#: the types JSON reads back as themselves (a float through its repr is the same float, bit for
#: bit, NaN and infinities included: ``json`` writes them as NaN/Infinity)
_SELF = frozenset({float, int, str, bool, type(None)})


def plain(obj: Any):
    """``json.loads(_canonical(obj))`` without the text: keys sorted, tuples made lists, other
    objects through :func:`_json_default`; a list of plain numbers copied whole."""
    t = type(obj)
    if t in _SELF:
        return obj
    if t is list or t is tuple:
        return list(obj) if _SELF.issuperset(map(type, obj)) else [plain(v) for v in obj]
    if t is dict and all(type(k) is str for k in obj):
        return {k: plain(obj[k]) for k in sorted(obj)}
    return json.loads(_canonical(obj))


def pack(payload: Mapping[str, Any]) -> bytes:
    """The stored body of a payload: gzip of its canonical JSON (~1 s of CPU for an FE run of 20
    simulated seconds, which a worker spends instead of the client)."""
    return gzip.compress(_canonical(payload).encode(), compresslevel=6, mtime=0)


#: case tables that no model reads (only :mod:`validate.compare` and :mod:`validate.check` do):
#: they are left out of the cache key, so changing a limit or a paper figure reuses every result
NON_MODEL_TABLES = ("thresholds", "reference")


#: the shared layer: what gmm and fem may import of validate (``tests/test_architecture.py``)
SHARED_LAYER = ("validate/case", "validate/errors.py", "validate/results.py", "validate/signals.py", "validate/motor.py",
                "validate/fourier.py", "validate/continuation.py")
#: the source that determines the numbers of a cached result (the model packages, the shared and the
#: run layer): editing reports, figures, the comparison or the commands keeps every cached result
MODEL_SOURCES = ("gmm", "fem") + SHARED_LAYER + ("validate/runs.py",)


def code_version() -> str:
    """The package version plus a digest of :data:`MODEL_SOURCES`: an editable install keeps its
    version while the models change under it, and a changed model is recomputed, never served stale."""
    return f"{validate.__version__}+src.{source_digest(Path(__file__).resolve().parents[1])}"


#: the last digest computed, beside the hash of the bytes it was computed from: an unchanged tree
#: is not parsed again by the next process (content-addressed: it cannot go stale)
DIGEST_MEMO = Path(__file__).resolve().parent / "__pycache__" / "source_digest.txt"


@functools.lru_cache(maxsize=8)
def source_digest(root: Path, sources: tuple[str, ...] = MODEL_SOURCES) -> str:
    """12 hex digits of the SHA-256 of the ``*.py`` files of ``sources`` (folders, searched
    recursively, or files) under ``root``: their paths and their code (:func:`code_of`), so a
    changed docstring, comment or layout keeps every cached result and a changed statement does not."""
    paths = [Path(root) / src for src in sources]
    files = [f for p in paths for f in (sorted(p.rglob("*.py")) if p.is_dir() else [p])]
    texts = [(str(f.relative_to(root)).encode(), f.read_bytes()) for f in files]
    raw = hashlib.sha256(str(Path(root).resolve()).encode())
    for name, text in texts:
        raw.update(hashlib.sha256(name).digest() + hashlib.sha256(text).digest())
    try:
        memo_raw, memo_digest = DIGEST_MEMO.read_text().split()
        if memo_raw == raw.hexdigest():
            return memo_digest
    except (OSError, ValueError):
        pass
    h = hashlib.sha256()
    for name, text in texts:
        h.update(name)
        h.update(code_of(text))
    digest = h.hexdigest()[:12]
    try:
        DIGEST_MEMO.parent.mkdir(exist_ok=True)
        replace_atomically(DIGEST_MEMO, f"{raw.hexdigest()} {digest}\n".encode())
    except OSError:
        pass                        # a read-only install parses every time
    return digest


def replace_atomically(path: Path, data: bytes) -> None:
    """Write ``data`` to a temporary file beside ``path``, then rename it into place: a reader sees
    the old file or the whole new one; on any error or interrupt the temporary file is removed."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def code_of(source: bytes) -> bytes:
    """The syntax tree of a module without its docstrings (``ast.dump``: no comments, no positions)."""
    tree = ast.parse(source)
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and body
                and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree).encode()


def model_hash(case) -> str:
    """SHA-256 of what the models see of a case: :attr:`validate.case.Case.raw` without :data:`NON_MODEL_TABLES`."""
    return content_hash({k: v for k, v in case.raw.items() if k not in NON_MODEL_TABLES})


@dataclass(frozen=True)
class CacheKey:
    """What a result depends on. ``digest`` names the entry on disk."""

    case_hash: str
    kind: str
    model: str
    settings: Mapping[str, Any]
    version: str

    def as_dict(self) -> dict:
        return {"case_hash": self.case_hash, "kind": self.kind, "model": self.model,
                "settings": json.loads(_canonical(self.settings)), "version": self.version}

    @property
    def digest(self) -> str:
        return hashlib.sha256(_canonical(self.as_dict()).encode()).hexdigest()


@dataclass
class CacheStats:
    hits: int = 0
    computed: int = 0
    corrupt: int = 0

    def as_dict(self) -> dict:
        return {"hits": self.hits, "computed": self.computed, "corrupt": self.corrupt}


class CorruptEntry(Exception):
    """An entry failed validation (reason in the message)."""


class Cache:
    """A directory of result entries.

    Parameters
    ----------
    root : str or Path, optional
        Cache directory; default ``$GMMVAL_CACHE`` or ``.gmmval-cache/`` in the working directory.
    enabled : bool
        With ``False`` every result is computed and nothing is read or written.
    """

    def __init__(self, root: str | Path | None = None, enabled: bool = True):
        self.root = Path(root or os.environ.get(ENV) or Path.cwd() / DEFAULT_DIR)
        self.enabled = enabled
        self.stats = CacheStats()

    def check(self, source: str = "the cache directory", write: bool = True) -> None:
        """Raise :class:`validate.errors.UserError` (one line naming the path and ``source``) if this
        cache cannot serve a run (the root a file, under a file, not makeable or, with ``write``,
        not writable; a kind folder a file, an entry a folder), before anything is computed."""
        if not self.enabled:
            return
        where = f"{source} {self.root}"
        advice = "; expected a writable directory (or --no-cache where the command has it)"
        try:
            mode = os.stat(self.root).st_mode
        except FileNotFoundError:
            mode = None
        except NotADirectoryError:
            raise UserError(f"{where}: is under a file{advice}") from None
        except OSError as exc:
            raise UserError(f"{where}: {exc.strerror}{advice}") from None
        if mode is not None and not stat.S_ISDIR(mode):
            raise UserError(f"{where}: is a file{advice}")
        if write:
            try:
                self.root.mkdir(parents=True, exist_ok=True)
                os.close((probe := tempfile.mkstemp(prefix=".probe-", suffix=".tmp", dir=self.root))[0])
                os.unlink(probe[1])
            except (FileExistsError, NotADirectoryError):
                raise UserError(f"{where}: is under a file{advice}") from None
            except OSError as exc:
                raise UserError(f"{where}: cannot be made or written ({exc.strerror}){advice}") from None
        elif mode is None:
            return
        for kind in os.scandir(self.root):
            if not KIND_PATTERN.fullmatch(kind.name):
                continue
            if not kind.is_dir():
                raise UserError(f"{where}: {kind.path} is a file where the cache keeps a folder of entries; "
                                "expected a folder (remove the file)")
            for entry in os.scandir(kind.path):
                if entry.name.endswith(".entry") and entry.is_dir():
                    raise UserError(f"{where}: {entry.path} is a folder where the cache keeps an entry file; "
                                    "expected a file (remove the folder)")

    def key(self, case, kind: str, model: str, settings: Mapping[str, Any] | None = None) -> CacheKey:
        """The key of a result of ``kind`` (:data:`KIND_PATTERN`) by ``model`` on ``case``."""
        if not KIND_PATTERN.fullmatch(kind):
            raise ValueError(f"kind {kind!r}: expected a plain lower-case name ({KIND_PATTERN.pattern})")
        return CacheKey(case_hash=model_hash(case), kind=kind, model=model, settings=dict(settings or {}),
                        version=code_version())

    def path(self, key: CacheKey) -> Path:
        return self.root / key.kind / f"{key.digest}.entry"

    def read(self, key: CacheKey) -> dict | None:
        """The stored ``to_dict`` payload, ``None`` if absent; raises :class:`CorruptEntry`."""
        p = self.path(key)
        try:
            blob = p.read_bytes()
        except FileNotFoundError:
            return None
        nl = blob.find(b"\n")
        if nl < 0:
            raise CorruptEntry(f"{p}: no header line")
        try:
            head = json.loads(blob[:nl])
        except ValueError:
            raise CorruptEntry(f"{p}: unreadable header") from None
        body = blob[nl + 1:]
        if not isinstance(head, dict) or head.get("format") != FORMAT:
            raise CorruptEntry(f"{p}: unknown format {head.get('format') if isinstance(head, dict) else head!r}")
        if head.get("key") != key.as_dict():
            raise CorruptEntry(f"{p}: header key does not match the requested key")
        if head.get("bytes") != len(body):
            raise CorruptEntry(f"{p}: body has {len(body)} bytes, header says {head.get('bytes')} (partial write?)")
        if hashlib.sha256(body).hexdigest() != head.get("sha256"):
            raise CorruptEntry(f"{p}: checksum mismatch")
        try:
            return json.loads(gzip.decompress(body))
        except (OSError, EOFError, ValueError) as exc:
            raise CorruptEntry(f"{p}: body does not decode ({exc})") from None

    def write(self, key: CacheKey, payload: Mapping[str, Any], body: bytes | None = None) -> Path:
        """Store a payload atomically (``body``: its :func:`pack` if already made, by a worker)."""
        p = self.path(key)
        p.parent.mkdir(parents=True, exist_ok=True)
        body = pack(payload) if body is None else body
        head = {"format": FORMAT, "key": key.as_dict(), "sha256": hashlib.sha256(body).hexdigest(),
                "bytes": len(body)}
        replace_atomically(p, json.dumps(head, sort_keys=True).encode() + b"\n" + body)
        return p

    def get(self, key: CacheKey, decode: Callable[[dict], T]) -> T | None:
        """The cached result, or ``None`` if absent or corrupt (a corrupt entry is deleted)."""
        if not self.enabled:
            return None
        try:
            payload = self.read(key)
            return None if payload is None else decode(payload)
        except (CorruptEntry, KeyError, TypeError, ValueError, AttributeError):     # corrupt, or not a result
            self.stats.corrupt += 1
            self.path(key).unlink(missing_ok=True)
        return None

    def get_or_compute(self, key: CacheKey, compute: Callable[[], T], decode: Callable[[dict], T]) -> T:
        """The cached result for ``key``; computed, stored and returned if absent or corrupt."""
        hit = self.get(key, decode)
        if hit is not None:
            self.stats.hits += 1
            return hit
        return self.put(key, encode(compute()), decode)

    def put(self, key: CacheKey, payload: Mapping[str, Any], decode: Callable[[dict], T],
            body: bytes | None = None) -> T:
        """Store a computed payload (``body``: its :func:`pack`, if made) under ``key`` and return
        it decoded: the one way a computed result enters the cache, here or from a worker."""
        self.stats.computed += 1
        if self.enabled:
            self.write(key, payload, body)
        return decode(payload)
