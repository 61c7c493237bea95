"""validate.cache: keys, atomic entries, corrupt entries recomputed (never read)."""
import gzip
import json

import numpy as np
import pytest

from validate.cache import Cache, CorruptEntry
from validate.case import load_case
from validate.results import ModalResult

from .conftest import TBEAM


@pytest.fixture(scope="module")
def modal(tbeam_case):
    from gmm.modes import modal_result

    return modal_result(tbeam_case, 3, points=11)


class Counter:
    """compute() for get_or_compute that counts its calls and returns a real result."""

    def __init__(self, result):
        self.result, self.calls = result, 0

    def __call__(self):
        self.calls += 1
        return self.result


def test_roundtrip_is_exact(tmp_path, tbeam_case, modal):
    cache = Cache(tmp_path)
    key = cache.key(tbeam_case, "modal", "gmm", {"modes": 3, "points": 11})
    compute = Counter(modal)
    a = cache.get_or_compute(key, compute, ModalResult.from_dict)
    b = cache.get_or_compute(key, compute, ModalResult.from_dict)
    assert compute.calls == 1 and cache.stats.hits == 1 and cache.stats.computed == 1
    # the fresh and the cached result are the same numbers, bit for bit
    np.testing.assert_array_equal(a.omega, modal.omega)
    np.testing.assert_array_equal(b.omega, modal.omega)
    for sa, sb in zip(a.shapes, b.shapes):
        np.testing.assert_array_equal(sa.v, sb.v)
    assert b.provenance == a.provenance


def test_key_depends_on_case_settings_model_and_version(tbeam_case, monkeypatch, tmp_path):
    import validate

    cache = Cache(tmp_path)
    base = cache.key(tbeam_case, "modal", "gmm", {"modes": 3})
    other_case = load_case(TBEAM, ["beams.1.length=0.35"])
    digests = {base.digest,
               cache.key(other_case, "modal", "gmm", {"modes": 3}).digest,
               cache.key(tbeam_case, "modal", "gmm", {"modes": 4}).digest,
               cache.key(tbeam_case, "modal", "fe", {"modes": 3}).digest,
               cache.key(tbeam_case, "response", "gmm", {"modes": 3}).digest}
    monkeypatch.setattr(validate, "__version__", "99.0")
    digests.add(cache.key(tbeam_case, "modal", "gmm", {"modes": 3}).digest)
    assert len(digests) == 6
    # the same content gives the same key (key order and file path do not matter)
    assert cache.key(load_case(TBEAM), "modal", "gmm", {"modes": 3}).as_dict()["case_hash"] == base.case_hash


def test_source_digest_follows_the_code(tmp_path):
    """An edited model file (same package version) gives a new key: no stale entry is served."""
    from validate.cache import source_digest

    (tmp_path / "gmm").mkdir()
    f = tmp_path / "gmm" / "rom.py"
    f.write_text("K = 1\n")
    before = source_digest(tmp_path, ("gmm",))
    f.write_text("K = 2\n")
    source_digest.cache_clear()
    assert source_digest(tmp_path, ("gmm",)) != before
    f.write_text("K = 1\n")
    source_digest.cache_clear()
    assert source_digest(tmp_path, ("gmm",)) == before
    # a docstring, a comment or the layout is not the code: the results stay
    f.write_text('"""The stiffness."""\n\nK = (\n    1)  # N/m\n')
    source_digest.cache_clear()
    assert source_digest(tmp_path, ("gmm",)) == before
    f.write_text('"""The stiffness."""\nK = 1\nL = "a string statement, not a docstring"\n')
    source_digest.cache_clear()
    edited = source_digest(tmp_path, ("gmm",))
    assert edited != before


def test_source_digest_of_an_unchanged_tree_is_not_parsed_again(tmp_path, monkeypatch):
    """The next process reads the digest of unchanged files off the memo; an edit parses again."""
    import validate.cache as vc

    monkeypatch.setattr(vc, "DIGEST_MEMO", tmp_path / "memo" / "source_digest.txt")
    (tmp_path / "gmm").mkdir()
    f = tmp_path / "gmm" / "rom.py"
    f.write_text("K = 1\n")
    vc.source_digest.cache_clear()
    first = vc.source_digest(tmp_path, ("gmm",))
    monkeypatch.setattr(vc, "code_of", lambda source: pytest.fail("parsed an unchanged tree"))
    vc.source_digest.cache_clear()
    assert vc.source_digest(tmp_path, ("gmm",)) == first
    monkeypatch.undo()
    monkeypatch.setattr(vc, "DIGEST_MEMO", tmp_path / "memo" / "source_digest.txt")
    f.write_text("K = 2\n")
    vc.source_digest.cache_clear()
    assert vc.source_digest(tmp_path, ("gmm",)) != first
    vc.source_digest.cache_clear()


def test_key_ignores_tables_no_model_reads(tbeam_case, tmp_path):
    """Tightening a threshold or editing a paper figure reuses every result (gmmval check
    --set thresholds.KEY=... must not recompute the FE runs); a model parameter does not."""
    cache = Cache(tmp_path)
    base = cache.key(tbeam_case, "response", "fe", {"omega": 32.34}).digest
    for over in (["thresholds.mac_min=0.5"], ["reference.steady_state.disp_amp_max_rel_err_pct=1.0"]):
        case = load_case(TBEAM, over)
        assert case.hash() != tbeam_case.hash()
        assert cache.key(case, "response", "fe", {"omega": 32.34}).digest == base
    assert cache.key(load_case(TBEAM, ["damping.c=0.03"]), "response", "fe", {"omega": 32.34}).digest != base


def _corruptions():
    def truncate(p):
        b = p.read_bytes()
        p.write_bytes(b[: len(b) // 2])

    def flip(p):
        b = bytearray(p.read_bytes())
        b[-20] ^= 0xFF
        p.write_bytes(bytes(b))

    def header(p):
        b = p.read_bytes()
        p.write_bytes(b"{not json" + b[b.index(b"\n"):])

    def empty(p):
        p.write_bytes(b"")

    def other_body(p):
        # a well-formed entry whose checksum matches, but whose payload is not a ModalResult
        head, _ = p.read_bytes().split(b"\n", 1)
        h = json.loads(head)
        import hashlib

        body = gzip.compress(b'{"omega": [1.0]}')
        h.update(sha256=hashlib.sha256(body).hexdigest(), bytes=len(body))
        p.write_bytes(json.dumps(h).encode() + b"\n" + body)

    return [truncate, flip, header, empty, other_body]


@pytest.mark.parametrize("damage", _corruptions(), ids=lambda f: f.__name__)
def test_corrupt_entry_is_recomputed_not_read(tmp_path, tbeam_case, modal, damage):
    cache = Cache(tmp_path)
    key = cache.key(tbeam_case, "modal", "gmm", {"modes": 3, "points": 11})
    cache.get_or_compute(key, Counter(modal), ModalResult.from_dict)
    damage(cache.path(key))
    if damage.__name__ != "other_body":
        with pytest.raises(CorruptEntry):
            cache.read(key)
    compute = Counter(modal)
    again = Cache(tmp_path)
    res = again.get_or_compute(key, compute, ModalResult.from_dict)
    assert compute.calls == 1 and again.stats.corrupt == 1
    np.testing.assert_array_equal(res.omega, modal.omega)
    # and the rewritten entry is whole again
    assert again.read(key) is not None
    third = Cache(tmp_path)
    third.get_or_compute(key, Counter(modal), ModalResult.from_dict)
    assert third.stats.hits == 1 and third.stats.corrupt == 0


def test_entry_of_another_key_is_not_read(tmp_path, tbeam_case, modal):
    """An entry copied under another key's name (or a hash collision) fails the header check."""
    cache = Cache(tmp_path)
    k1 = cache.key(tbeam_case, "modal", "gmm", {"modes": 3})
    k2 = cache.key(tbeam_case, "modal", "gmm", {"modes": 5})
    cache.write(k1, modal.to_dict())
    cache.path(k2).write_bytes(cache.path(k1).read_bytes())
    with pytest.raises(CorruptEntry, match="key"):
        cache.read(k2)


def test_leftover_temp_file_is_ignored(tmp_path, tbeam_case, modal):
    """A write killed before its rename leaves only a .tmp file: the entry reads as absent."""
    cache = Cache(tmp_path)
    key = cache.key(tbeam_case, "modal", "gmm", {"modes": 3})
    cache.path(key).parent.mkdir(parents=True)
    (cache.path(key).parent / f".{cache.path(key).stem}.abc.tmp").write_bytes(b"partial")
    assert cache.read(key) is None
    compute = Counter(modal)
    cache.get_or_compute(key, compute, ModalResult.from_dict)
    assert compute.calls == 1


def test_disabled_cache_neither_reads_nor_writes(tmp_path, tbeam_case, modal):
    cache = Cache(tmp_path, enabled=False)
    key = cache.key(tbeam_case, "modal", "gmm", {})
    compute = Counter(modal)
    cache.get_or_compute(key, compute, ModalResult.from_dict)
    cache.get_or_compute(key, compute, ModalResult.from_dict)
    assert compute.calls == 2 and not any(tmp_path.iterdir())


def test_location_from_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("GMMVAL_CACHE", str(tmp_path / "c"))
    assert Cache().root == tmp_path / "c"
    monkeypatch.delenv("GMMVAL_CACHE")
    monkeypatch.chdir(tmp_path)
    assert Cache().root == tmp_path / ".gmmval-cache"


# ---------------------------------------------------------------- the payload without the JSON text


def _same(a, b) -> bool:
    """Equal values of equal types, dict keys in the same order, NaN equal to NaN."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float):
        return (a != a and b != b) or (a == b and np.signbit(a) == np.signbit(b))
    return a == b


def _json_roundtrip(obj):
    from validate.cache import _canonical

    return json.loads(_canonical(obj))


from hypothesis import given, settings, strategies as st  # noqa: E402

_leaf = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=True, allow_infinity=True),
                  st.text(max_size=4), st.floats(width=64).map(np.float64), st.integers(-5, 5).map(np.int64),
                  st.lists(st.floats(), max_size=3).map(np.asarray), st.booleans().map(np.bool_))
_tree = st.recursive(_leaf, lambda kids: st.one_of(
    st.lists(kids, max_size=4), st.lists(kids, max_size=3).map(tuple),
    st.dictionaries(st.text(max_size=3), kids, max_size=4),
    st.dictionaries(st.integers(-3, 3), kids, max_size=3)), max_leaves=25)


@settings(max_examples=300, deadline=None)
@given(_tree)
def test_plain_is_what_json_reads_back(obj):
    """cache.plain, which the executor's payloads go through, equals the canonical-JSON round trip
    it replaces: types, key order, NaN, -0.0, numpy scalars and arrays."""
    from validate.cache import plain

    assert _same(plain(obj), _json_roundtrip(obj))


def test_payload_of_an_fe_run_is_the_json_round_trip(tbeam_case, modal):
    """The real payloads: a modal result and a short corotational FE response (time series, the
    harmonics' int keys, provenance) encode as canonical JSON reads them back, bit for bit."""
    from fem.transient import fem_response
    from validate.cache import encode

    fe = fem_response(tbeam_case, 32.0, 0.0002, t_max=0.05, element="corotational", element_length=0.3 / 4)
    for result in (modal, fe):
        assert _same(encode(result), _json_roundtrip(result.to_dict()))
