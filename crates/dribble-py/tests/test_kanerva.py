"""KanervaCoder: indices equal a numpy brute force over the coder's own prototypes (radius =
every prototype within it, else the nearest; k nearest = the k smallest distances, ties to
the lower index), batches equal single points, the seed fixes the prototypes, bad inputs
raise, pickling and files keep everything."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dribble import KanervaCoder


def unit(coder: KanervaCoder, x) -> np.ndarray:
    """A state's unit coordinates, with the crate's operations (f64, then rounded to f32)."""
    lo, span = coder.low, coder.high - coder.low
    t = (np.asarray(x, dtype=np.float64) - lo) / span
    out = np.empty(t.shape, dtype=np.float32)
    for j, periodic in enumerate(coder.wrap):
        if periodic:
            r = np.fmod(t[j], 1.0)
            r = r + 1.0 if r < 0 else r  # f64::rem_euclid
            u = np.float32(r)
            out[j] = np.float32(0.0) if u >= 1.0 else u
        else:
            out[j] = np.float32(min(max(t[j], 0.0), 1.0))
    return out


def distances(coder: KanervaCoder, x) -> np.ndarray:
    """Every prototype's distance to ``x`` in f32, accumulated as the crate does (periodic
    dimensions first, then the others, each in order)."""
    p, q = coder.unit_prototypes, unit(coder, x)
    wrap = coder.wrap
    order = [j for j in range(coder.dims) if wrap[j]] + [j for j in range(coder.dims) if not wrap[j]]
    acc = np.zeros(p.shape[0], dtype=np.float32)
    for j in order:
        d = np.abs(p[:, j] - q[j])
        if wrap[j]:
            d = np.minimum(d, np.float32(1.0) - d)
        if coder.norm == "linf":
            acc = np.maximum(acc, d)
        elif coder.norm == "l1":
            acc = acc + d
        else:
            acc = acc + d * d
    return acc


def brute_force(coder: KanervaCoder, x) -> list[int]:
    d = distances(coder, x)
    order = np.argsort(d, kind="stable")  # equal distances: the lower index first
    if coder.radius is None:
        return sorted(order[: coder.k].tolist())
    r = np.float32(coder.radius)
    bound = r * r if coder.norm == "l2" else r
    within = [int(i) for i in order if d[i] <= bound]  # nearest first, ties to the lower index
    if coder.k is not None:
        within = within[: coder.k]
    return sorted(within) if within else [int(order[0])]


@st.composite
def coder_case(draw):
    d = draw(st.integers(1, 6))
    wrap = [draw(st.booleans()) for _ in range(d)]
    low = [draw(st.floats(-100, 100)) for _ in range(d)]
    high = [lo + draw(st.floats(0.5, 400)) for lo in low]
    n = draw(st.integers(1, 300))
    norm = draw(st.sampled_from(["linf", "linf", "l1", "l2"]))
    search = draw(st.sampled_from(["auto", "plain", "scan", "window", "tree"]))
    kind = draw(st.sampled_from(["k", "radius", "both"]))
    act = {}
    if kind in ("k", "both"):
        act["k"] = draw(st.integers(1, n))
    if kind in ("radius", "both"):
        act["radius"] = draw(st.floats(0.01, 0.6))
    seed = draw(st.integers(0, 2**64 - 1))
    # Points inside and outside the bounds (clamped, or wrapped around several turns).
    pts = [
        [draw(st.floats(lo - 2 * (hi - lo), hi + 2 * (hi - lo))) for lo, hi in zip(low, high)]
        for _ in range(draw(st.integers(1, 12)))
    ]
    kwargs = dict(wrap=wrap, norm=norm, search=search, seed=seed, **act)
    return low, high, n, kwargs, pts


@settings(max_examples=120, deadline=None)
@given(coder_case())
def test_indices_equal_a_brute_force(case):
    low, high, n, kwargs, pts = case
    c = KanervaCoder(low, high, n, **kwargs)
    want = [brute_force(c, p) for p in pts]
    got = [c.indices(p).tolist() for p in pts]
    assert got == want
    assert all(g == sorted(set(g)) and g for g in got)
    batch = c.indices_batch(np.array(pts))
    assert [np.asarray(b).tolist() for b in batch] == want
    if c.num_active is not None:
        assert batch.dtype == np.uint32 and batch.shape == (len(pts), c.num_active)


def test_radius_activates_exactly_the_prototypes_within_it_and_falls_back_to_the_nearest():
    c = KanervaCoder.at_states([[1.0], [2.0], [8.0]], [0.0], [10.0], radius=0.15)
    assert c.indices([1.5]).tolist() == [0, 1]
    assert c.indices([5.5]).tolist() == [2]  # none within 1.5 m: the nearest
    assert c.seed is None and c.num_active is None
    np.testing.assert_allclose(c.prototypes[:, 0], [1.0, 2.0, 8.0], rtol=1e-6)


def test_angles_wrap_around():
    c = KanervaCoder([0, 0.0], [360, 28.3], 500, k=6, wrap=[True, False], seed=7)
    a = c.indices([350.0, 10.0])
    np.testing.assert_array_equal(c.indices([-10.0, 10.0]), a)
    np.testing.assert_array_equal(c.indices([710.0, 10.0]), a)
    # and the distance runs along the circle: a prototype at 1 degree is near 359 degrees
    near = KanervaCoder.at_states([[1.0, 0.0], [180.0, 0.0]], [0, 0], [360, 1], k=1, wrap=[True, False])
    assert near.indices([359.0, 0.0]).tolist() == [0]


def test_the_seed_gives_the_rust_crates_prototypes():
    # The Rust test kanerva::tests::the_pins_of_the_python_suite_come_from_the_crate asserts
    # these values from the kanerva crate alone (Builder::uniform with Pcg64Mcg::seed_from_u64(42)).
    c = KanervaCoder([0, 0], [1, 1], 64, k=3, seed=42)
    assert c.unit_prototypes[0].tolist() == [np.float32(0.26154596), np.float32(0.9462651)]
    assert c.unit_prototypes[63].tolist() == [np.float32(0.24853933), np.float32(0.5587304)]
    assert c.indices([0.5, 0.5]).tolist() == [12, 14, 37]


def test_the_seed_fixes_the_prototypes():
    a = KanervaCoder([0, 0], [1, 1], 64, k=3, seed=42)
    b = KanervaCoder([0, 0], [1, 1], 64, k=3, seed=42)
    c = KanervaCoder([0, 0], [1, 1], 64, k=3, seed=43)
    np.testing.assert_array_equal(a.unit_prototypes, b.unit_prototypes)
    assert not np.array_equal(a.unit_prototypes, c.unit_prototypes)
    assert a.seed == 42 and a.unit_prototypes.dtype == np.float32
    u = a.unit_prototypes
    assert ((u >= 0) & (u < 1)).all() and u.shape == (64, 2)


def test_visits_and_adapt_move_rare_prototypes_reproducibly():
    def run():
        c = KanervaCoder([0, 0], [1, 1], 200, k=4, seed=3)
        pts = np.array([[(i % 40) / 200.0, (i // 40) / 125.0] for i in range(1000)])
        v = c.visit_batch(pts)
        assert v.shape == (1000, 4)
        assert c.visit_counts.sum() == 4000 and c.remembered_states == 1000
        report = c.adapt(seed=5, max_fraction=0.5)
        return c, report

    c, report = run()
    assert len(report["moved"]) == 100 and report["to_states"] + report["splits"] <= 100
    assert c.num_prototypes == 200 and c.visit_counts.sum() == 0 and c.remembered_states == 0
    corner = (c.prototypes < 0.25).all(axis=1).sum()
    assert corner > 80, corner
    d, again = run()
    np.testing.assert_array_equal(c.unit_prototypes, d.unit_prototypes)
    np.testing.assert_array_equal(report["moved"], again["moved"])
    with pytest.raises(ValueError, match="row 1: value 1 is not finite"):
        c.visit_batch([[0.5, 0.5], [0.5, np.nan]])
    assert c.visit_counts.sum() == 4 and c.remembered_states == 1  # the row before it counts
    c.reset_visits()
    c.record_visits([0, 0, 5])
    assert c.visit_counts[0] == 2 and c.visit_counts[5] == 1
    c.reset_visits()
    assert c.visit_counts.sum() == 0


@pytest.mark.parametrize(
    "call, exc, match",
    [
        (lambda c: c.indices([np.nan, 1.0]), ValueError, "value 0 is not finite"),
        (lambda c: c.indices([1.0, np.inf]), ValueError, "value 1 is not finite"),
        (lambda c: c.indices([1.0]), ValueError, r"shape \(2,\)"),
        (lambda c: c.indices([[1.0, 2.0]]), ValueError, r"shape \(2,\)"),
        (lambda c: c.indices(["a", "b"]), ValueError, "real numbers"),
        (lambda c: c.indices_batch([1.0, 2.0]), ValueError, r"shape \(n, 2\)"),
        (lambda c: c.indices_batch([[1.0, 2.0], [np.nan, 0.0]]), ValueError, "row 1: value 0 is not finite"),
        (lambda c: c.visit_batch([[0.0, np.inf], [1.0, 2.0]]), ValueError, "row 0: value 1"),
        (lambda c: c.record_visits([50]), ValueError, "indices"),
        (lambda c: c.record_visits([-1]), ValueError, "indices"),
        (lambda c: c.record_visits([0.5]), TypeError, "integers"),
        (lambda c: c.adapt(seed=1, max_fraction=2.0), ValueError, "max_fraction"),
        (lambda c: c.adapt(seed=1, spread=0.0), ValueError, "spread"),
        (lambda c: c.adapt(seed=-1), ValueError, "seed"),
    ],
)
def test_bad_inputs_raise(call, exc, match):
    c = KanervaCoder([0, 0], [1, 1], 50, k=3)
    with pytest.raises(exc, match=match):
        call(c)
    assert c.visit_counts.sum() == 0  # a failed call counts nothing


@pytest.mark.parametrize(
    "args, kwargs, exc, match",
    [
        (([0], [1], 10), {}, ValueError, "give k"),
        (([0], [1], 10), {"k": 2, "radius": -0.1}, ValueError, "radius"),
        (([0], [1], 10), {"k": 0}, ValueError, "k"),
        (([0], [1], 10), {"k": 11}, ValueError, "k = 11"),
        (([0], [1], 10), {"k": 2.5}, TypeError, "k must be an integer"),
        (([0], [1], 10), {"radius": -0.1}, ValueError, "radius"),
        (([0], [1], 10), {"radius": np.nan}, ValueError, "radius"),
        (([0], [1], 10), {"radius": "0.1"}, TypeError, "radius"),
        (([0], [1], 0), {"k": 1}, ValueError, "prototypes"),
        (([1], [0], 10), {"k": 1}, ValueError, "dimension 0"),
        (([0, 0], [1, np.inf], 10), {"k": 1}, ValueError, "dimension 1"),
        (([0, 0], [1], 10), {"k": 1}, ValueError, "low and high"),
        (([], [], 10), {"k": 1}, ValueError, "low and high"),
        (([0], [1], 10), {"k": 1, "wrap": [True, False]}, ValueError, "wrap"),
        (([0], [1], 10), {"k": 1, "wrap": "yes"}, TypeError, "wrap"),
        (([0], [1], 10), {"k": 1, "norm": "l3"}, ValueError, "norm"),
        (([0], [1], 10), {"k": 1, "search": "fast"}, ValueError, "search"),
        (([0], [1], 10), {"k": 1, "seed": 2**64}, ValueError, "seed"),
        (([0], [1], 10), {"k": 1, "seed": 1.5}, ValueError, "seed"),
    ],
)
def test_bad_coders_raise(args, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        KanervaCoder(*args, **kwargs)


def test_names_are_the_crates():
    """The norms and searches the binding accepts are the crate's (`Norm::ALL`, `Search::ALL`): each builds a
    coder that reports it back, and a wrong one is refused with the list."""
    from dribble import kanerva

    assert kanerva._NORMS == ("linf", "l1", "l2")
    assert kanerva._SEARCHES == ("auto", "plain", "scan", "window", "tree")
    for norm in kanerva._NORMS:
        for search in kanerva._SEARCHES:
            c = KanervaCoder([0], [1], 20, k=2, norm=norm, search=search, seed=1)
            assert (c.norm, c.search) == (norm, search)
            assert c.effective_search in kanerva._SEARCHES[1:]
    with pytest.raises(ValueError, match=r"norm must be one of \['linf', 'l1', 'l2'\], got 'L2'"):
        KanervaCoder([0], [1], 20, k=2, norm="L2")


def test_bad_states_for_at_states():
    with pytest.raises(ValueError, match=r"row 1, value 0 is not finite"):
        KanervaCoder.at_states([[0.0], [np.nan]], [0], [1], k=1)
    with pytest.raises(ValueError, match=r"shape \(n, 1\)"):
        KanervaCoder.at_states([[0.0, 1.0]], [0], [1], k=1)
    with pytest.raises(ValueError, match="k = 3"):
        KanervaCoder.at_states([[0.0], [1.0]], [0], [1], k=3)


def test_pickle_save_and_load_keep_prototypes_and_visits(tmp_path):
    rng = np.random.default_rng(3)
    x = rng.uniform(-10, 370, size=(40, 3))
    c = KanervaCoder([0, 0, -1], [360, 20, 1], 300, radius=0.12, wrap=[True, False, False], norm="l2", seed=9)
    c.visit_batch(x[:20])
    want = c.indices_batch(x)
    copies = [pickle.loads(pickle.dumps(c)), KanervaCoder.from_bytes(c.to_bytes())]
    path = tmp_path / "kanerva.bin"
    c.save(path)
    copies.append(KanervaCoder.load(path))
    for copy in copies:
        assert (copy.seed, copy.radius, copy.norm, copy.num_prototypes) == (9, 0.12, "l2", 300)
        np.testing.assert_array_equal(copy.unit_prototypes, c.unit_prototypes)
        np.testing.assert_array_equal(copy.visit_counts, c.visit_counts)
        assert copy.remembered_states == 20
        got = copy.indices_batch(x)
        assert [g.tolist() for g in got] == [w.tolist() for w in want]
        # adapting the copy and the original with one seed gives the same prototypes
        a, b = copy.adapt(seed=4), pickle.loads(pickle.dumps(c)).adapt(seed=4)
        np.testing.assert_array_equal(a["moved"], b["moved"])
    data = bytearray(path.read_bytes())
    data[-1] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="checksum"):
        KanervaCoder.load(path)
    with pytest.raises(ValueError):
        KanervaCoder.from_bytes(b"not a Kanerva coder")
    with pytest.raises(OSError):
        KanervaCoder.load(tmp_path / "missing.bin")
    assert "prototypes=300" in repr(c) and len(c) == 300
