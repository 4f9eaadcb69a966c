from __future__ import annotations

import dataclasses
import json
from dataclasses import replace

import pytest

from daf.configs import CONFIGS, KINDS, config_names, get_config, named_config, with_overrides
from daf.training import ConfigError, config_from_dict
from daf.training.config import config_to_dict
from daf.training.validation import validate

REQUIRED = {
    "tool-use", "stack", "kitchen-pixels", "kitchen-tea", "kitchen-coffee-finetune",
    "tool-use-paper", "stack-paper", "kitchen-pixels-paper", "kitchen-coffee-scratch",
    "tool-use-mlp", "stack-mlp", "tool-use-gcplanet", "stack-gcplanet",
    "kitchen-pixels-gcplanet", "synthetic-fast",
}


def leaves(obj: object) -> int:
    """The number of leaf fields of a dataclass tree."""
    total = 0
    for f in dataclasses.fields(obj):  # type: ignore[arg-type]
        value = getattr(obj, f.name)
        total += leaves(value) if dataclasses.is_dataclass(value) else 1
    return total


def test_the_named_configurations_are_few_valid_and_round_trip() -> None:
    assert REQUIRED <= set(CONFIGS) and len(CONFIGS) <= 20
    assert config_names()[:5] == ["tool-use", "stack", "kitchen-pixels", "kitchen-tea",
                                  "kitchen-coffee-finetune"]
    for name, named in CONFIGS.items():
        assert named.name == name and named.kind in KINDS
        assert 20 < len(named.description) <= 200 and "\n" not in named.description
        validate(named.config)
        assert leaves(named.config) <= 60, name
        text = json.dumps(config_to_dict(named.config))
        assert config_from_dict(json.loads(text)) == named.config, name


def test_the_recipes_differ_from_the_papers_method_where_documented() -> None:
    paper, rec = get_config("tool-use-paper"), get_config("tool-use")
    assert rec == replace(paper, loop=replace(paper.loop, affordance_probes=4,
                                              eval_num_samples=3000))
    assert get_config("tool-use-mlp") == replace(
        paper, model=replace(paper.model, dynamics="mlp"))
    gc = get_config("stack-gcplanet")
    assert gc.method == "gc-planet" and gc.model.reward_head and gc.loop.goal_labels == "own"
    fine, scratch = get_config("kitchen-coffee-finetune"), get_config("kitchen-coffee-scratch")
    assert fine.init_fresh == ("proposal",) and scratch.init_fresh == ()
    assert (fine.loop.seed_episodes, fine.loop.total_episodes) == (20, 300)
    assert fine.model == scratch.model == get_config("kitchen-tea").model  # fine-tunable
    pixels = get_config("kitchen-pixels")
    assert pixels.env.kwargs == {"obs": "image", "camera": "high", "bead_view_scale": 3.0}
    assert pixels.optim.augment_shift == 1 and pixels.planner.param_proposal == 0.9


def test_an_unknown_name_gets_the_nearest_names_in_one_short_line() -> None:
    with pytest.raises(ConfigError) as err:
        named_config("stak")
    msg = str(err.value)
    assert msg.startswith("unknown configuration 'stak'; nearest: stack")
    assert "`daf configs` lists them all" in msg and len(msg) < 200
    with pytest.raises(ConfigError, match=r"^unknown configuration 'zzzz' \("):
        named_config("zzzz")


def test_overrides_replace_fields_by_dotted_path() -> None:
    base = get_config("tool-use")
    cfg = with_overrides(base, {"loop.affordance_probes": 0, "seed": 3})
    assert cfg == replace(base, seed=3, loop=replace(base.loop, affordance_probes=0))
    with pytest.raises(ConfigError, match="loop has no field 'probes'; allowed: .*affordance"):
        with_overrides(base, {"loop.probes": 1})
    with pytest.raises(ConfigError, match="unknown field 'loops'"):
        with_overrides(base, {"loops.x": 1})
