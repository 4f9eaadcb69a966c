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


