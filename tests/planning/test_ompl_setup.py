import pytest

from graspplan.planning.ompl_setup import ompl_seed_from, quiet_ompl


def test_ompl_seed_is_nonzero_32_bit_and_depends_on_the_seed():
    seeds = [ompl_seed_from(s) for s in range(50)]
    assert all(0 < s < 2**32 for s in seeds)
    assert len(set(seeds)) == 50
    assert ompl_seed_from(7) == ompl_seed_from(7)


def test_unknown_log_level_lists_the_choices():
    with pytest.raises(ValueError, match="debug, info, warn, error, none"):
        quiet_ompl("loud")
