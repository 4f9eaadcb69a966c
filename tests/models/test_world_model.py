from __future__ import annotations

import pytest
import torch

import daf
from daf.models import DAFModel, ModelConfig, ModelConfigError
from daf.models.heads import RewardHead
from daf.training.envs import obs_shape

LIB = daf.make("synthetic").library
OBS = obs_shape(daf.make("synthetic"))  # (K + 2,)
B = 5


@pytest.mark.parametrize("dynamics", ["recurrent", "mlp"])
def test_shapes_of_every_part(dynamics: str) -> None:
    cfg = ModelConfig(latent_dim=8, hidden_dim=16, rnn_dim=12, dynamics=dynamics)  # type: ignore[arg-type]
    model = DAFModel(LIB, OBS, cfg)
    z = model.encode(torch.randn(B, *OBS))
    assert z.shape == (B, 8)
    s = model.initial(z)
    assert s.shape == (B, 8 + (12 if dynamics == "recurrent" else 0))
    torch.testing.assert_close(model.latent(s), z)
    skill = torch.randint(LIB.num_skills, (B,))
    params = torch.rand(B, LIB.max_params) * 2 - 1
    s2 = model.transition(s, skill, params)
    assert s2.shape == s.shape
    assert model.affordance_logits(model.latent(s2), skill, params).shape == (B,)
    assert model.proposal_logits(z).shape == (B, LIB.num_skills)


@pytest.mark.parametrize("dynamics", ["recurrent", "mlp"])
def test_a_shared_first_state_gives_the_rows_of_the_expanded_one(dynamics: str) -> None:
    cfg = ModelConfig(latent_dim=8, hidden_dim=16, rnn_dim=12, dynamics=dynamics)  # type: ignore[arg-type]
    model = DAFModel(LIB, OBS, cfg)
    assert model.shares_first_state
    with torch.no_grad():
        s1 = model.transition(model.initial(model.encode(torch.randn(1, *OBS))),
                              torch.tensor([0]), torch.zeros(1, LIB.max_params))  # h != 0
        skill = torch.randint(LIB.num_skills, (B,))
        params = torch.rand(B, LIB.max_params) * 2 - 1
        torch.testing.assert_close(model.transition(s1, skill, params),
                                   model.transition(s1.expand(B, -1), skill, params))
        z1 = model.latent(s1)
        torch.testing.assert_close(model.affordance_logits(z1, skill, params),
                                   model.affordance_logits(z1.expand(B, -1), skill, params))
        # M latents against k M skills read as the latents repeated k times
        z, two = torch.randn(B, 8), torch.cat([skill, skill.flip(0)])
        both = torch.cat([params, -params])  # (2B, P)
        torch.testing.assert_close(model.affordance_logits(z, two, both),
                                   model.affordance_logits(torch.cat([z, z]), two, both))
        with pytest.raises(ValueError, match="must be a multiple"):
            model.affordance_logits(z[:3], skill, params)


def test_a_step_without_gradients_is_the_gru_cell_of_training() -> None:
    """Planning (no gradient recorded) runs the GRU equations with folded biases and in-place
    gates; training autograds through nn.GRUCell. Both give the same next state, for a
    state per row and for one shared state, and training's gradient still flows."""
    cfg = ModelConfig(latent_dim=8, hidden_dim=16, rnn_dim=12, dynamics="recurrent")
    model = DAFModel(LIB, OBS, cfg)
    s = model.transition(model.initial(model.encode(torch.randn(B, *OBS))),
                         torch.randint(LIB.num_skills, (B,)), torch.rand(B, LIB.max_params))
    skill = torch.randint(LIB.num_skills, (B,))
    params = torch.rand(B, LIB.max_params) * 2 - 1
    trained = model.transition(s, skill, params)  # grad enabled: nn.GRUCell
    assert trained.requires_grad
    with torch.inference_mode():
        planned = model.transition(s.detach(), skill, params)
        shared = model.transition(s[:1].detach(), skill, params)
    torch.testing.assert_close(planned, trained.detach())
    expanded = model.transition(s[:1].expand(B, -1), skill, params)
    torch.testing.assert_close(shared, expanded.detach())
    trained.sum().backward()
    assert model.dynamics.cell.weight_hh.grad is not None  # type: ignore[union-attr]


def test_skill_vector_is_one_hot_plus_masked_params() -> None:
    model = DAFModel(LIB, OBS, ModelConfig(latent_dim=4, hidden_dim=8))
    goal = LIB.goal_skill("chain")  # no parameters
    knock = LIB.index("knock(door)")  # two parameters
    params = torch.tensor([[0.5, -0.5], [0.5, -0.5]])
    u = model.skill_vector(torch.tensor([goal, knock]), params)
    assert u.shape == (2, LIB.num_skills + LIB.max_params)
    assert u[0, goal] == 1 and u[0].sum() == 1  # params masked away
    torch.testing.assert_close(u[1, LIB.num_skills :], params[1])
    # masked parameters cannot change any prediction
    z = torch.randn(1, 4)
    other = torch.tensor([[-1.0, 1.0]])
    g = torch.tensor([goal])
    torch.testing.assert_close(
        model.affordance_logits(z, g, params[:1]), model.affordance_logits(z, g, other)
    )


def test_fourier_features_follow_the_masked_params() -> None:
    model = DAFModel(LIB, OBS, ModelConfig(latent_dim=4, hidden_dim=8, param_octaves=3))
    goal, knock = LIB.goal_skill("chain"), LIB.index("knock(door)")
    params = torch.tensor([[0.5, -0.25], [0.5, -0.25]])
    u = model.skill_vector(torch.tensor([goal, knock]), params)
    s, p = LIB.num_skills, LIB.max_params
    assert u.shape == (2, s + p * (1 + 2 * 3))
    assert u[0].sum() == 1  # a skill without parameters: every feature masked, cos(0) too
    torch.testing.assert_close(u[1, s : s + p], params[1])
    angles = params[1, :, None] * torch.pi * torch.tensor([1.0, 2.0, 4.0])  # (P, L)
    expected = torch.cat([torch.sin(angles), torch.cos(angles)], dim=-1).flatten()
    # knock(door) uses both of the library's parameter slots
    torch.testing.assert_close(u[1, s + p :], expected)


def _band_accuracy(octaves: int, steps: int = 100) -> float:
    """How well f_A, *through f_trans*, learns in ``steps`` updates that a skill afforded
    after knock(door) iff its theta_0 was in [0.25, 0.45] (a window as narrow as the hook's
    graspable band), as accuracy on fresh theta_0 in [-0.05, 0.75]."""
    torch.manual_seed(0)
    cfg = ModelConfig(latent_dim=32, hidden_dim=128, rnn_dim=128, param_octaves=octaves)
    model = DAFModel(LIB, OBS, cfg)
    knock, probe = LIB.index("knock(door)"), 0
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)

    def logits(theta: torch.Tensor) -> torch.Tensor:
        n = theta.shape[0]
        s1 = model.initial(model.encode(torch.zeros(1, OBS[0])))
        s2 = model.transition(s1.expand(n, -1), torch.full((n,), knock), theta)
        return model.affordance_logits(model.latent(s2), torch.full((n,), probe),
                                       torch.zeros(n, LIB.max_params))

    def band(theta: torch.Tensor) -> torch.Tensor:
        return (theta[:, 0] > 0.25) & (theta[:, 0] < 0.45)

    for _ in range(steps):
        theta = torch.rand(64, LIB.max_params) * 2 - 1
        loss = torch.nn.functional.binary_cross_entropy_with_logits(logits(theta),
                                                                    band(theta).float())
        opt.zero_grad()
        loss.backward()
        opt.step()
    theta = torch.rand(2000, LIB.max_params) * 2 - 1
    theta[:, 0] = theta[:, 0] * 0.4 + 0.35
    with torch.no_grad():
        return float(((logits(theta) > 0) == band(theta)).float().mean())


def test_fourier_features_learn_a_narrow_parameter_window_sooner() -> None:
    # measured: 0.72 raw, 0.96 with 4 octaves (with the Tool-Use sizes, D = 64 and 256
    # units: 0.76 and 0.98 after 100 updates, 0.96 and 0.98 after 300). f_A on theta
    # directly learns the window as well without the features (0.99 both).
    raw, fourier = _band_accuracy(0), _band_accuracy(4)
    assert fourier > 0.95 and fourier > raw + 0.1, (raw, fourier)


def test_reward_head_is_task_conditioned() -> None:
    head = RewardHead(ModelConfig(latent_dim=4, hidden_dim=8), num_tasks=3)
    out = head(torch.randn(B, 4), torch.tensor([0, 1, 2, 0, 1]))
    assert out.shape == (B,)


def test_optional_reward_head_is_built_on_request() -> None:
    assert DAFModel(LIB, OBS, ModelConfig(hidden_dim=8)).reward is None
    assert DAFModel(LIB, OBS, ModelConfig(hidden_dim=8, reward_head=True)).reward is not None


@pytest.mark.parametrize(
    "cfg, field",
    [
        (ModelConfig(latent_dim=0), "latent_dim"),
        (ModelConfig(hidden_dim=-3), "hidden_dim"),
        (ModelConfig(dynamics="lstm"), "dynamics"),  # type: ignore[arg-type]
        (ModelConfig(encoder="cnn"), "encoder"),  # type: ignore[arg-type]
        (ModelConfig(param_octaves=-1), "param_octaves"),
        (ModelConfig(dropout=-0.1), "dropout"),
        (ModelConfig(dropout=1.0), "dropout"),
        (ModelConfig(dropout=True), "dropout"),
        (ModelConfig(dropout="0.1"), "dropout"),  # type: ignore[arg-type]
    ],
)
def test_bad_model_config_names_the_field(cfg: ModelConfig, field: str) -> None:
    with pytest.raises(ModelConfigError, match=f"model.{field}"):
        DAFModel(LIB, OBS, cfg)


def test_observation_decoder_is_built_on_request_for_state_vectors_only() -> None:
    assert DAFModel(LIB, OBS, ModelConfig(hidden_dim=8)).decoder is None
    with pytest.raises(RuntimeError, match="no observation decoder"):
        DAFModel(LIB, OBS, ModelConfig(hidden_dim=8)).decode_obs(torch.zeros(2, 64))
    model = DAFModel(LIB, OBS, ModelConfig(latent_dim=4, hidden_dim=8, obs_decoder=True))
    assert model.decode_obs(torch.zeros(3, 4)).shape == (3, *OBS)
    with pytest.raises(ModelConfigError,
                       match="model.decoder_target=.obs. decodes state vectors only"):
        DAFModel(LIB, (16, 16, 3), ModelConfig(encoder="resnet", obs_decoder=True))
    with pytest.raises(ModelConfigError, match="model.obs_decoder must be true or false"):
        DAFModel(LIB, OBS, ModelConfig(obs_decoder=1))  # type: ignore[arg-type]
    with pytest.raises(ModelConfigError, match="model.decoder_target='pixels' is unknown"):
        DAFModel(LIB, OBS, ModelConfig(decoder_target="pixels"))  # type: ignore[arg-type]


def test_mlp_encoder_rejects_images() -> None:
    with pytest.raises(ModelConfigError, match="state vector"):
        DAFModel(LIB, (16, 16, 3), ModelConfig())


def test_task_conditioned_proposal_needs_and_reads_the_task() -> None:
    env = daf.make("tool-use")
    lib, shape = env.library, obs_shape(env)
    env.close()
    torch.manual_seed(0)
    model = DAFModel(lib, shape, ModelConfig(latent_dim=16, hidden_dim=32, rnn_dim=32,
                                             task_proposal=True))
    assert model.task_proposal and not DAFModel(lib, shape, ModelConfig()).task_proposal
    z = torch.randn(5, 16)
    with pytest.raises(ValueError, match="needs task"):
        model.proposal_logits(z)
    one = model.proposal_logits(z, torch.tensor([1]))  # one task for every row
    assert one.shape == (5, lib.num_skills)
    assert torch.allclose(one, model.proposal_logits(z, torch.ones(5, dtype=torch.long)))
    assert not torch.allclose(one, model.proposal_logits(z, torch.tensor([0])))
    with pytest.raises(ModelConfigError, match="task_proposal"):
        ModelConfig(task_proposal=1).validate()  # type: ignore[arg-type]


def test_obs_norm_standardises_what_the_encoder_reads_and_is_saved() -> None:
    cfg = ModelConfig(latent_dim=4, hidden_dim=8, obs_norm=True, obs_decoder=True)
    model = DAFModel(LIB, OBS, cfg)
    assert not model.obs_norm_fitted
    obs = torch.randn(200, *OBS) * 0.3 + 2.0
    obs[:, 0] = 0.5 + 0.001 * torch.randn(200)  # an entry that hardly varies
    model.fit_obs_norm(obs)
    assert model.obs_norm_fitted
    mu, sigma = obs.mean(0), obs.std(0)
    torch.testing.assert_close(model.normalize_obs(obs)[:, 1:], ((obs - mu) / sigma)[:, 1:])
    torch.testing.assert_close(model.obs_scale[0], torch.tensor(0.05))  # the floor
    torch.testing.assert_close(model.encode(obs), model.encoder((obs - mu) / model.obs_scale))
    # the decoder predicts the standardised observation and reports it in raw units
    z = torch.randn(3, 4)
    torch.testing.assert_close(model.decode_obs(z),
                               model.decoder(z) * model.obs_scale + model.obs_shift)
    torch.testing.assert_close(model.reconstruction_scale(), model.obs_scale)
    # mu and sigma travel with the state dict; a model without obs_norm has no such entries
    again = DAFModel(LIB, OBS, cfg)
    again.load_state_dict(model.state_dict())
    assert again.obs_norm_fitted
    torch.testing.assert_close(again.encode(obs), model.encode(obs))
    plain = DAFModel(LIB, OBS, ModelConfig(latent_dim=4, hidden_dim=8, obs_decoder=True))
    assert plain.obs_norm_fitted and plain.reconstruction_scale() is None
    assert not any(k.startswith("obs_") for k in plain.state_dict())
    with pytest.raises(RuntimeError, match="obs_norm=False"):
        plain.fit_obs_norm(obs)
    with pytest.raises(ValueError, match="at least 2 observations"):
        DAFModel(LIB, OBS, cfg).fit_obs_norm(obs[:1])


def test_obs_norm_is_for_state_vectors_and_a_bool() -> None:
    with pytest.raises(ModelConfigError, match="model.obs_norm standardises state vectors only"):
        DAFModel(LIB, (16, 16, 3), ModelConfig(encoder="resnet", obs_norm=True))
    with pytest.raises(ModelConfigError, match="model.obs_norm must be true or false"):
        DAFModel(LIB, OBS, ModelConfig(obs_norm=1))  # type: ignore[arg-type]


def test_dropout_thins_every_hidden_layer_in_training_and_none_when_planning() -> None:
    from torch import nn

    plain = DAFModel(LIB, OBS, ModelConfig(latent_dim=8, hidden_dim=16, rnn_dim=12))
    assert not any(isinstance(m, nn.Dropout) for m in plain.modules())
    cfg = ModelConfig(latent_dim=8, hidden_dim=16, rnn_dim=12, dropout=0.5, reward_head=True,
                      obs_decoder=True)
    model = DAFModel(LIB, OBS, cfg)
    for net in (model.encoder.net, model.affordance.net, model.proposal.net,
                model.dynamics.decoder, model.decoder, model.reward.net):  # type: ignore[union-attr]
        kinds = [type(m) for m in net]  # type: ignore[union-attr]
        hidden = kinds.count(nn.ReLU)
        assert hidden >= 1 and kinds.count(nn.Dropout) == hidden
        for i, kind in enumerate(kinds):
            if kind is nn.ReLU:
                assert kinds[i + 1] is nn.Dropout
    z = torch.randn(B, 8)
    skill = torch.randint(LIB.num_skills, (B,))
    params = torch.rand(B, LIB.max_params) * 2 - 1
    model.train()
    with torch.no_grad():
        a, b = (model.affordance_logits(z, skill, params) for _ in range(2))
    assert not torch.equal(a, b)  # a fresh mask per call
    model.eval()
    with torch.no_grad():
        a, b = (model.affordance_logits(z, skill, params) for _ in range(2))
        shared = model.affordance_logits(z[:1], skill, params)  # one z against B skills
        expanded = model.affordance_logits(z[:1].expand(B, -1), skill, params)
    assert torch.equal(a, b)
    torch.testing.assert_close(shared, expanded)
