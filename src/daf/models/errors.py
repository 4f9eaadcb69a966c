"""Errors raised for bad model configurations."""


class ModelConfigError(ValueError):
    """A model configuration field outside what is allowed (one-line message)."""
