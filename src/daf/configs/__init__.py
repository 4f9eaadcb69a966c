"""The named configurations: a few complete runs, each saying what it is for.

``daf configs`` lists them; ``daf train NAME`` trains one, and any field can be overridden
(``daf train stack --config.loop.total-episodes 500``). Four kinds:

* recommended: the best measured recipe of each setting (``tool-use``, ``stack``,
  ``kitchen-pixels``, ``kitchen-tea``, ``kitchen-coffee-finetune``);
* paper: the paper's method as it states it (``*-paper``, ``kitchen-coffee-scratch``);
* baseline: the paper's baselines, DAF without the RNN (``*-mlp``) and GC-PlaNet
  (``*-gcplanet``);
* test: small runs on the synthetic lock chain, for tests and a first try.

The choices of the recommended recipes beyond the paper, with what each measured, are in
``docs/design.md``.
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any, Literal

from daf.training.config import ConfigError, RunConfig

Kind = Literal["recommended", "paper", "baseline", "test"]
KINDS: tuple[Kind, ...] = ("recommended", "paper", "baseline", "test")


@dataclass(frozen=True)
class NamedConfig:
    """A run configuration with its name and a one-line description of what it is for."""

    name: str
    kind: Kind
    description: str
    config: RunConfig


def _collect() -> dict[str, NamedConfig]:
    from daf.configs import kitchen, synthetic, tool_use

    named = (*tool_use.CONFIGS, *kitchen.CONFIGS, *synthetic.CONFIGS)
    out = {c.name: c for c in named}
    if len(out) != len(named):
        raise RuntimeError("two named configurations share a name")
    return out


CONFIGS: dict[str, NamedConfig] = _collect()


def config_names() -> list[str]:
    """Every configuration name, recommended ones first."""
    return [c.name for kind in KINDS for c in CONFIGS.values() if c.kind == kind]


def named_config(name: str) -> NamedConfig:
    """The configuration called ``name``; an unknown name raises :class:`ConfigError` with
    the nearest names."""
    if name in CONFIGS:
        return CONFIGS[name]
    near = difflib.get_close_matches(name, list(CONFIGS), n=3, cutoff=0.5)
    hint = f"; nearest: {', '.join(near)}" if near else ""
    raise ConfigError(f"unknown configuration {name!r}{hint} (`daf configs` lists them all)")


def get_config(name: str) -> RunConfig:
    """The :class:`RunConfig` of the configuration called ``name``."""
    return named_config(name).config


def with_overrides(cfg: RunConfig, overrides: Mapping[str, Any]) -> RunConfig:
    """``cfg`` with each ``{"section.field": value}`` (or a top-level field) replaced; an
    unknown path raises :class:`ConfigError` naming the allowed fields."""
    for path, value in overrides.items():
        parts = path.split(".")
        if len(parts) > 2:
            raise ConfigError(f"override {path!r}: expected 'section.field' or 'field'")
        top = {f.name for f in dataclasses.fields(cfg)}
        if parts[0] not in top:
            raise ConfigError(f"override {path!r}: unknown field {parts[0]!r}; allowed: "
                              f"{', '.join(sorted(top))}")
        if len(parts) == 1:
            cfg = replace(cfg, **{parts[0]: value})
            continue
        section = getattr(cfg, parts[0])
        names = {f.name for f in dataclasses.fields(section)} if dataclasses.is_dataclass(
            section) else set()
        if parts[1] not in names:
            raise ConfigError(f"override {path!r}: {parts[0]} has no field {parts[1]!r}; "
                              f"allowed: {', '.join(sorted(names))}")
        cfg = replace(cfg, **{parts[0]: replace(section, **{parts[1]: value})})
    return cfg


__all__ = ["CONFIGS", "KINDS", "NamedConfig", "config_names", "get_config", "named_config",
           "with_overrides"]
