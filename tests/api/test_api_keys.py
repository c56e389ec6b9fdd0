"""The API takes the spec's keys generically (``**options``): a key misspelt, even one
given as None, is one HeliCosimError naming it and the key meant, before anything runs;
a campaign's own keyword misspelt names the keyword meant."""
import pytest

import heli_cosim
from heli_cosim import HeliCosimError


@pytest.mark.parametrize("key, meant", [("stop_tme", "stop_time"),
                                        ("alow_ignored_values", "allow_ignored_values"),
                                        ("real_tim", "real_time")])
def test_a_misspelt_key_is_refused_naming_the_key_meant(key, meant):
    for value in (None, 1):
        with pytest.raises(HeliCosimError, match=rf"unknown key '{key}' \(did you mean "
                                                 rf"{meant}\?\)"):
            heli_cosim.simulate("hover", **{key: value})


def test_a_campaigns_own_keyword_misspelt_names_the_one_meant():
    with pytest.raises(HeliCosimError, match=r"montecarlo: unknown keyword 'workrs' \(did "
                                             r"you mean workers\?\)"):
        heli_cosim.montecarlo(runs=2, workrs=1)
    with pytest.raises(HeliCosimError, match=r"steps: unknown keyword 'resolutoin'"):
        heli_cosim.steps("0.01", resolutoin=0.01)
