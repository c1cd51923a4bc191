"""Per-model registries: a value kept for a compiled `mujoco.MjModel`, keyed by its id, that lives as long as the
model (a scene kept in a cache stays registered however many models a long-running worker builds after it, and a
reused id never finds a dead model's value)."""

from __future__ import annotations

import weakref
from typing import Any, TypeVar

import mujoco

__all__ = ["lookup", "remember"]

T = TypeVar("T")
Registry = dict[int, tuple[weakref.ref, Any]]


def remember(registry: Registry, model: mujoco.MjModel, value: T) -> tuple[weakref.ref, T]:
    """Keep `value` for `model` in `registry`; the entry goes with the model. Returns the entry."""
    key = id(model)

    def forget(ref: weakref.ref) -> None:  # the model is gone: its id may be reused
        if registry.get(key, (None,))[0] is ref:
            del registry[key]

    entry = (weakref.ref(model, forget), value)
    registry[key] = entry
    return entry


def lookup(registry: Registry, model: mujoco.MjModel) -> tuple[weakref.ref, Any] | None:
    """`model`'s entry in `registry`, or None where it has none (or an entry of a dead model with its id)."""
    hit = registry.get(id(model))
    return hit if hit is not None and hit[0]() is model else None
