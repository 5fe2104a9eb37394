"""The memoized loop models of the schedule design: keyed by every field's value, equal to an unmemoized build."""

from mprc.analysis.discrete import DiscreteLoop
from mprc.analysis.loop_cache import baseline, config_key, g_prime
from mprc.analysis.resonator_loop import resonator_loop
from mprc.config import preset


def test_equal_configurations_share_one_entry_and_a_changed_field_gets_its_own():
    a, b = preset("corrected"), preset("corrected")
    changed = a.replace({"speed.K_p_As_per_rad": 1.1 * a["speed.K_p_As_per_rad"]})
    assert a is not b and config_key(a) == config_key(b) and hash(config_key(a)) == hash(config_key(b))
    assert config_key(changed) != config_key(a)
    assert baseline(a, 1.0) is baseline(b, 1) and baseline(changed, 1.0) is not baseline(a, 1.0)
    assert resonator_loop(a, "speed_ext_1", 600.0) is resonator_loop(b, "speed_ext_1", 600)


def test_memoized_g_prime_is_the_discrete_loops_own():
    cfg = preset("corrected")
    loop = DiscreteLoop(cfg, 0.7)
    assert g_prime(cfg, "current", 0.7, 420.0) == complex(loop.current_prime(420.0))
    assert g_prime(cfg, "speed", 0.7, 420.0) == complex(loop.speed_prime(420.0))
    # a loop with another speed PI is another entry: its G' differs
    slower = cfg.replace({"speed.K_p_As_per_rad": 0.5 * cfg["speed.K_p_As_per_rad"]})
    assert abs(g_prime(slower, "speed", 0.7, 420.0) / g_prime(cfg, "speed", 0.7, 420.0) - 1) > 0.01
