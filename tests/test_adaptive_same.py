"""The fast `revsub.kernel.adaptive` chooses exactly what the old one did.

`adaptive_reference` is a frozen copy of the module before its speed-ups. For every revolved
shape of examples/, examples/composed/ and tests/v1_models/ (their own profiles, chain profiles
among them, and axis profiles also with their poles interpolated), at several tolerances and
with the ring count free or a multiple of the shape's segments, both must give the same
`Sampling` to the bit (samples, tangents, ring count, flags), or fail with the same message.
`curve_reference` likewise holds `revsub.kernel.curve`'s limit points and tangents.
"""

import pathlib

import adaptive_reference as ref
import curve_reference
import numpy as np
import pytest

from revsub.kernel import adaptive, curve
from revsub.lang.source import Source
from revsub.model import load

ROOT = pathlib.Path(__file__).resolve().parents[1]
FILES = sorted((ROOT / "examples").glob("*.rsub")) + \
    sorted((ROOT / "examples" / "composed").glob("*.rsub")) + \
    sorted((ROOT / "tests" / "v1_models").glob("*.rsub"))
#: tolerances relative to the profile's size (its bounding box's diagonal)
RELS = (1e-2, 3e-3, 1e-3, 3e-4, 1e-4)


def _profiles():
    """[(id, call)]: every revolved shape's profile as the two modules' entry points take it."""
    out = []
    for path in FILES:
        model = load(Source.from_file(str(path)))
        for name, shape in model.shapes.items():
            if not hasattr(shape, "profile"):
                continue  # a shape expression: its leaves are shapes of their own
            p = shape.profile
            tag = f"{path.parent.name}/{path.stem}:{name}"
            segs = shape.segments if "segments" in shape.spec.spans else None
            if p.pieces is not None:
                pts = np.vstack([np.asarray(q.points, float) for q in p.pieces])
                args = shape._chain_args()
                out.append((f"{tag}:chain", pts, "chain", (p.pieces,), args, segs))
                continue
            args = shape._args()
            out.append((tag, p.points, "poly", (p.points, p.tensions), args, segs))
            if args["kind"] == "axis" and args["poles"] == "pi":
                out.append((f"{tag}:poles", p.points, "poly", (p.points, p.tensions),
                            {**args, "poles": "interpolate"}, segs))
    return out


PROFILES = _profiles()


def _call(module, how, data, args, tol, segments):
    try:
        if how == "chain":
            return module.adaptive_chain_sampling(*data, tol, segments=segments, **args)
        return module.adaptive_sampling(*data, tol, segments=segments, **args)
    except ValueError as exc:
        return f"ValueError: {exc}"


def _bits(a: np.ndarray) -> tuple:
    return a.dtype.str, a.shape, np.ascontiguousarray(a).tobytes()


def test_the_cases_cover_every_kind():
    kinds = {(how, args.get("kind", "chain"), args.get("poles"), args.get("ends"))
             for _, _, how, _, args, _ in PROFILES}
    assert ("poly", "axis", "pi", "interpolate") in kinds
    assert ("poly", "axis", "interpolate", "interpolate") in kinds
    assert ("poly", "closed", "pi", "interpolate") in kinds
    assert ("poly", "open", "pi", "extend") in kinds
    assert any(how == "chain" for how, *_ in kinds)
    assert len(PROFILES) >= 30


@pytest.mark.parametrize("case", PROFILES, ids=[c[0] for c in PROFILES])
def test_the_same_samples_as_the_reference(case):
    _, pts, how, data, args, segs = case
    size = float(np.hypot(*np.ptp(pts, axis=0)))
    compared = 0
    for rel in RELS:
        for segments in {None, segs}:
            tol = rel * size
            old = _call(ref, how, data, args, tol, segments)
            new = _call(adaptive, how, data, args, tol, segments)
            if isinstance(old, str) or isinstance(new, str):
                assert old == new, (rel, segments)
                continue
            where = (rel, segments)
            assert new.ring == old.ring, where
            assert (new.closed, new.first_pole, new.last_pole) == \
                (old.closed, old.first_pole, old.last_pole), where
            assert _bits(new.samples) == _bits(old.samples), where
            assert _bits(new.tangents) == _bits(old.tangents), where
            assert new.size == old.size, where
            compared += 1
    assert compared > 0  # at least one tolerance gives a sampling: something was compared


@pytest.mark.parametrize("seed", range(6))
def test_limit_masks_the_same_as_the_reference(seed):
    rng = np.random.default_rng(seed)
    B = int(rng.integers(1, 9))
    # tensions as the levels leave them: near 1, and the coarse ones (cos, cosh, 1) themselves
    left = np.r_[rng.uniform(-1.0, 8.0, B), 1.0 + rng.uniform(-1e-6, 1e-6, B), 1.0]
    right = np.r_[rng.uniform(-1.0, 8.0, B), 1.0 + rng.uniform(-1e-6, 1e-6, B), 4.0]
    for fast, old in ((curve.vertex_limit_masks, curve_reference.vertex_limit_masks),
                      (curve.limit_masks, curve_reference.limit_masks)):
        (lim, tan), (lim0, tan0) = fast(left, right), old(left, right)
        assert _bits(lim) == _bits(lim0) and _bits(tan) == _bits(tan0), fast.__name__
    assert _bits(curve.end_tangent_mask(left, right)) == \
        _bits(curve_reference.end_tangent_mask(left, right))


@pytest.mark.parametrize("seed", range(8))
def test_limit_curve_the_same_as_the_reference(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(5, 12))
    pts = rng.uniform(0.0, 10.0, (n, 2))
    pts[int(rng.integers(1, n - 2))] = pts[int(rng.integers(1, n - 2))]  # maybe a double point
    corner = int(rng.integers(2, n - 2))
    pts = np.insert(pts, corner, [pts[corner], pts[corner]], axis=0)  # a sharp, triple point
    if seed % 2:  # the triple point across the closed polygon's first and last vertices
        pts = np.roll(pts, -corner - 1, axis=0)
    for closed, ends in ((True, "interpolate"), (False, "interpolate"), (False, "extend")):
        n_seg = pts.shape[0] if closed else pts.shape[0] - 1
        tens = np.where(rng.random(n_seg) < 0.5, 1.0, rng.uniform(-1.0, 6.0, n_seg))
        for level in (0, 2, 5):
            p, t = curve.subdivide_curve(pts, tens, level, closed=closed, ends=ends)
            new = curve.limit_curve(p, t, closed=closed, ends=ends)
            old = curve_reference.limit_curve(p, t, closed=closed, ends=ends)
            assert _bits(new[0]) == _bits(old[0]), (closed, ends, level)
            assert _bits(new[1]) == _bits(old[1]), (closed, ends, level)
            if closed:  # the first m vertices alone: the first m rows of the whole
                m = int(rng.integers(1, p.shape[0] + 1))
                part = curve.limit_curve(p, t, closed=True, first=m)
                assert _bits(part[0]) == _bits(old[0][:m]) and \
                    _bits(part[1]) == _bits(old[1][:m]), (level, m)


@pytest.mark.parametrize("slack", [adaptive.SUM_SLACK, 1e15])
def test_the_estimates_of_all_ring_counts_at_once_are_each_ones(monkeypatch, slack):
    """`_Profile.estimates` gives `_Profile.estimate` of every ring count (with a slack so
    large that every count is taken the slow way, too)."""
    monkeypatch.setattr(adaptive, "SUM_SLACK", slack)
    batch = adaptive._Profile.estimates
    seen = []

    def checked(self, rings, tol):
        got = batch(self, rings, tol)
        assert got == {R: self.estimate(R, tol) for R in rings}
        seen.append(len(rings))
        return got

    monkeypatch.setattr(adaptive._Profile, "estimates", checked)
    for _, pts, how, data, args, _segs in PROFILES[::3]:
        size = float(np.hypot(*np.ptp(pts, axis=0)))
        for rel in (1e-2, 1e-3):
            _call(adaptive, how, data, args, rel * size, None)
    assert len(seen) >= 10


def test_the_same_errors_as_the_reference():
    """Tolerances too small for the kernel's limits fail with the reference's messages."""
    failed = 0
    for _, pts, how, data, args, segs in PROFILES[::4]:
        size = float(np.hypot(*np.ptp(pts, axis=0)))
        for rel in (1e-9,):
            old = _call(ref, how, data, args, rel * size, segs)
            new = _call(adaptive, how, data, args, rel * size, segs)
            if isinstance(old, str) or isinstance(new, str):
                assert new == old
                failed += 1
            else:
                assert new.ring == old.ring and _bits(new.samples) == _bits(old.samples)
    assert failed > 0
