from __future__ import annotations

import pytest
import torch
from torch.nn import functional as F

import daf
from daf.models import DAFModel, ModelConfig, ModelConfigError
from daf.models.ensemble import DAFEnsemble, EnsembleModel, build_model
from daf.planning import PlannerConfig, ShootingPlanner
from daf.training.envs import obs_shape

ENV = daf.make("synthetic")
LIB = ENV.library
OBS = obs_shape(ENV)
CFG = ModelConfig(latent_dim=8, hidden_dim=16, rnn_dim=12)
B = 6


def first_weight(model: DAFModel) -> torch.Tensor:
    """The weight of f_A's first layer (differs between independently initialised models)."""
    layer = model.affordance.net[0]
    assert isinstance(layer, torch.nn.Linear)
    return layer.weight


def _members(n: int, dynamics: str = "recurrent") -> list[DAFModel]:
    torch.manual_seed(0)
    cfg = ModelConfig(latent_dim=8, hidden_dim=16, rnn_dim=12, dynamics=dynamics)  # type: ignore[arg-type]
    return [DAFModel(LIB, OBS, cfg).eval() for _ in range(n)]


def _rollout(model: object, obs: torch.Tensor, skills: torch.Tensor, params: torch.Tensor
             ) -> tuple[torch.Tensor, torch.Tensor]:
    """f_A logits after two transitions and f_pi logits there."""
    m = model  # a LatentModel
    s = m.initial(m.encode(obs))  # type: ignore[attr-defined]
    for _ in range(2):
        s = m.transition(s, skills, params)  # type: ignore[attr-defined]
    z = m.latent(s)  # type: ignore[attr-defined]
    return m.affordance_logits(z, skills, params), m.proposal_logits(z)  # type: ignore[attr-defined]


@pytest.mark.parametrize("combine", ["mean", "min"])
def test_members_are_rolled_out_apart_and_combined_per_step(combine: str) -> None:
    members = _members(2) + _members(1, "mlp")  # a heterogeneous ensemble works too
    ens = EnsembleModel(members, combine)
    obs = torch.randn(B, *OBS)
    skills = torch.randint(LIB.num_skills, (B,))
    params = torch.rand(B, LIB.max_params) * 2 - 1
    with torch.no_grad():
        got_a, got_pi = _rollout(ens, obs, skills, params)
        each = [_rollout(m, obs, skills, params) for m in members]
    a = torch.stack([e[0] for e in each])  # (M, B)
    if combine == "min":
        torch.testing.assert_close(got_a, a.min(dim=0).values)
    else:  # the geometric mean of the members' probabilities
        torch.testing.assert_close(torch.sigmoid(got_a),
                                   torch.sigmoid(a).prod(dim=0) ** (1 / 3))
    # f_pi: the mixture of the members' proposals
    mix = torch.stack([F.softmax(e[1], dim=-1) for e in each]).mean(dim=0)
    torch.testing.assert_close(F.softmax(got_pi, dim=-1), mix)
    assert not torch.allclose(a[0], a[1])  # the members differ, so the test can fail


def test_an_ensemble_of_one_plans_as_its_member() -> None:
    (member,) = _members(1)
    obs, _ = ENV.reset(seed=0)
    x = torch.as_tensor(obs["state"])[None]
    goal = LIB.goal_skill("chain")
    cfg = PlannerConfig(num_samples=128, horizon=4)
    alone = ShootingPlanner(member, LIB, cfg).sample(x, goal, torch.Generator().manual_seed(1))
    for combine in ("mean", "min"):
        ens = EnsembleModel([member], combine)
        assert ens.shares_first_state
        got = ShootingPlanner(ens, LIB, cfg).sample(x, goal, torch.Generator().manual_seed(1))
        torch.testing.assert_close(got.skills, alone.skills)
        torch.testing.assert_close(got.log_scores, alone.log_scores, atol=1e-4, rtol=1e-4)


def test_a_pessimistic_ensemble_ranks_down_what_one_member_doubts() -> None:
    """Two members that disagree on a step: "min" scores it as the doubtful one does,
    "mean" between the two; one member alone keeps its own belief."""
    sure, doubtful = _members(2)
    last = doubtful.affordance.net[-1]
    assert isinstance(last, torch.nn.Linear)
    with torch.no_grad():  # the doubtful member believes nothing is afforded
        last.bias.fill_(-20.0)
    obs = torch.randn(B, *OBS)
    skills = torch.randint(LIB.num_skills, (B,))
    params = torch.zeros(B, LIB.max_params)
    with torch.no_grad():
        a_sure = torch.sigmoid(_rollout(sure, obs, skills, params)[0])
        a_min = torch.sigmoid(_rollout(EnsembleModel([sure, doubtful], "min"), obs, skills,
                                       params)[0])
        a_mean = torch.sigmoid(_rollout(EnsembleModel([sure, doubtful], "mean"), obs, skills,
                                        params)[0])
    assert bool((a_min < 1e-6).all())
    assert bool((a_mean < a_sure).all()) and bool((a_mean > a_min).all())


def test_built_ensembles_have_distinct_members_and_round_trip() -> None:
    cfg = ModelConfig(latent_dim=8, hidden_dim=16, rnn_dim=12, ensemble_size=3)
    assert isinstance(build_model(LIB, OBS, ModelConfig()), DAFModel)
    torch.manual_seed(0)
    ens = build_model(LIB, OBS, cfg)
    assert isinstance(ens, DAFEnsemble) and len(ens.member_models()) == 3
    w = [first_weight(m) for m in ens.member_models()]
    assert not torch.equal(w[0], w[1]) and not torch.equal(w[1], w[2])
    assert sum(p.numel() for p in ens.parameters()) == 3 * sum(
        p.numel() for p in ens.member_models()[0].parameters())
    again = build_model(LIB, OBS, cfg)
    again.load_state_dict(ens.state_dict())
    obs = torch.randn(B, *OBS)
    skills = torch.randint(LIB.num_skills, (B,))
    params = torch.rand(B, LIB.max_params) * 2 - 1
    with torch.no_grad():
        for got, want in zip(_rollout(again.eval(), obs, skills, params),
                             _rollout(ens.eval(), obs, skills, params), strict=True):
            torch.testing.assert_close(got, want)


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"ensemble_size": 0}, "ensemble_size"),
    ({"ensemble_size": 17}, "ensemble_size"),
    ({"ensemble_size": 2.0}, "ensemble_size"),
    ({"ensemble_combine": "max"}, "ensemble_combine"),
])
def test_bad_ensemble_config_names_the_field(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ModelConfigError, match=f"model.{field}"):
        ModelConfig(**kwargs).validate()  # type: ignore[arg-type]


def test_ensemble_of_nothing_or_of_other_libraries_is_refused() -> None:
    with pytest.raises(ValueError, match="at least one member"):
        EnsembleModel([])
    other = DAFModel(daf.make("synthetic", num_locks=5).library,
                     obs_shape(daf.make("synthetic", num_locks=5)), CFG)
    with pytest.raises(ValueError, match="one skill library"):
        EnsembleModel([_members(1)[0], other])
    with pytest.raises(ValueError, match="allowed: mean, min"):
        EnsembleModel(_members(1), "max")


def test_thinned_members_are_fixed_distinct_subnetworks_of_a_dropout_model() -> None:
    from torch import nn

    from daf.models.ensemble import FixedMask, thinned_members

    cfg = ModelConfig(latent_dim=8, hidden_dim=16, rnn_dim=12, dropout=0.5)
    model = DAFModel(LIB, OBS, cfg)
    model.eval()
    members = thinned_members(model, 3, torch.Generator().manual_seed(0))
    assert any(isinstance(m, nn.Dropout) for m in model.modules())  # the model untouched
    for member in members:
        assert not any(isinstance(m, nn.Dropout) for m in member.modules())
        masks = [m.keep for m in member.modules() if isinstance(m, FixedMask)]
        assert masks and all(set(k.unique().tolist()) <= {0.0, 2.0} for k in masks)
    obs = torch.randn(B, *OBS)
    skill = torch.randint(LIB.num_skills, (B,))
    params = torch.rand(B, LIB.max_params) * 2 - 1
    with torch.no_grad():
        logits = [m.affordance_logits(m.encode(obs), skill, params) for m in members]
        again = members[0].affordance_logits(members[0].encode(obs), skill, params)
        full = model.affordance_logits(model.encode(obs), skill, params)
    assert torch.equal(logits[0], again)  # deterministic
    assert not torch.equal(logits[0], logits[1]) and not torch.equal(logits[0], full)
    ensemble = EnsembleModel(members, "mean")
    with torch.no_grad():
        z = ensemble.encode(obs)
        assert ensemble.affordance_logits(z, skill, params).shape == (B,)
    with pytest.raises(ValueError, match="model.dropout > 0"):
        thinned_members(DAFModel(LIB, OBS, ModelConfig(hidden_dim=8)), 2, torch.Generator())
