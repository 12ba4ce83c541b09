"""The protocol's seed ranges are disjoint, cover what they claim and are enforced."""
import pytest

from agents.evaluation import seeds


def test_ranges_are_disjoint_and_ordered():
    rs = seeds.RANGES
    for a, b in zip(rs, rs[1:]):
        assert a.stop <= b.start
    assert rs[-1].stop <= 2**32  # numpy's legacy seeding limit
    for r in rs:
        assert seeds.purpose_of(r.start) == r.name
        assert seeds.purpose_of(r.stop - 1) == r.name


def test_training_runs_cannot_reach_validation_or_test():
    seeds.check_training_run(0, 256, 0)
    seeds.check_training_run(7, 16, 5_000_000)  # a resumed run
    last = seeds.TRAINING.stop - 1
    seeds.check_training_run(last, 1)
    with pytest.raises(seeds.SeedRangeError, match="training range"):
        seeds.check_training_run(last, 2)
    with pytest.raises(seeds.SeedRangeError, match="training range"):
        seeds.check_training_run(seeds.VALIDATION.start, 1)
    with pytest.raises(seeds.SeedRangeError, match="training range"):
        seeds.check_training_run(-1, 4)


def test_named_seed_lists():
    v = seeds.VALIDATION.seeds(5)
    assert v == list(range(seeds.VALIDATION.start, seeds.VALIDATION.start + 5))
    t = seeds.TEST.seeds(100, offset=100)
    assert all(s in seeds.TEST for s in t) and not set(t) & set(v)
    with pytest.raises(seeds.SeedRangeError):
        seeds.TEST.seeds(10, offset=seeds.TEST.stop - seeds.TEST.start - 5)
    with pytest.raises(seeds.SeedRangeError, match="no protocol range"):
        seeds.purpose_of(seeds.TEST.stop)
