"""scripts/probe_kitchen_failures.py: its classes of a get-coffee episode, on the exploration
cells of the coffee chain's stages (drawer, hand, mug place, tea, mug beans, hopper beans,
mug coffee) and on prefixes of them."""

from __future__ import annotations

from script_loader import load_script

# a get-coffee episode: drawer opened, mug taken, re-grasped, filled with beans, poured into
# the hopper, placed on the machine's platform where coffee falls in
CHAIN = [(0, 0, 1, 0, 0, 0, 0), (2, 0, 1, 0, 0, 0, 0), (2, 1, 0, 0, 0, 0, 0),
         (2, 0, 3, 0, 0, 0, 0), (2, 2, 0, 0, 0, 0, 0), (2, 0, 4, 0, 2, 0, 0),
         (2, 2, 0, 0, 2, 0, 0), (2, 2, 0, 0, 0, 2, 0), (2, 0, 5, 0, 0, 2, 2)]


def test_each_prefix_of_the_coffee_chain_is_classed_by_its_furthest_stage() -> None:
    classify = load_script("probe_kitchen_failures").classify
    assert classify(CHAIN, True) == "success"
    assert classify(CHAIN, False) == "coffee-not-fetched"
    assert classify(CHAIN[:8], False) == "no-coffee"
    assert classify(CHAIN[:7], False) == "hopper-not-filled"
    assert classify(CHAIN[:5], False) == "mug-not-filled"
    assert classify(CHAIN[:2], False) == "mug-not-held"


def test_a_few_beans_in_the_mug_are_not_enough() -> None:
    classify = load_script("probe_kitchen_failures").classify
    # the mug under the bean tap got 1-4 beans (bucket 1), then was poured
    cells = [*CHAIN[:5], (2, 0, 4, 0, 1, 0, 0), (2, 2, 0, 0, 1, 0, 0), (2, 2, 0, 0, 0, 1, 0)]
    assert classify(cells, False) == "mug-not-filled"
