"""A stage config derived from a domain settings dataclass (:mod:`armstone.settings`), so that each
default, unit, bound and description is written once, in the domain.

``PlannerConfig = config_model(TcppSettings, "PlannerConfig", __name__)`` is a :class:`StageConfig` whose
fields are the dataclass's, with its units (``"3 cm"`` parses), bounds and docs;
``settings_from(TcppSettings, cfg)`` builds the dataclass back from such a config.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from typing import Annotated, Any

from pydantic import AfterValidator, Field, create_model

from armstone.pipeline import units
from armstone.pipeline.stage import StageConfig
from armstone.settings import out_of_bounds, setting_fields, spell_bounds

_UNIT_TYPES = {"m": units.Metres, "s": units.Seconds, "rad": units.Radians, "m/s": units.MetresPerSecond,
               "rad/s": units.RadiansPerSecond, "m/s^2": units.MetresPerSecond2, "Hz": units.Hertz}


def config_model(cls: type, name: str, module: str, doc: str | None = None, *, exclude: tuple[str, ...] = (),
                 extra: dict[str, tuple[Any, Any]] | None = None,
                 base: type[StageConfig] = StageConfig) -> type[StageConfig]:
    """A :class:`StageConfig` named ``name`` in ``module`` (the stage module, which binds it to that
    name, so it pickles) with one field per :func:`armstone.settings.setting` of ``cls`` (except
    ``exclude``), then the stage-only fields ``extra`` (``name -> (type, Field(...))``). ``base``, a
    subclass of :class:`StageConfig` without fields, may add methods and validators across fields.

    Raises
    ------
    TypeError
        If a field of ``cls`` is neither a setting nor excluded (it would have no documentation).
    """
    hints = typing.get_type_hints(cls)
    documented = {f.name for f in setting_fields(cls)}
    undocumented = [f.name for f in dataclasses.fields(cls) if f.name not in documented and f.name not in exclude]
    if undocumented:
        raise TypeError(f"{cls.__name__}: {undocumented} are not settings (armstone.settings.setting) nor excluded")
    fields: dict[str, Any] = {}
    for f in setting_fields(cls):
        if f.name in exclude:
            continue
        meta = f.metadata
        tp = hints[f.name]
        optional = _is_optional(tp)
        if meta["unit"] is not None:
            tp = _UNIT_TYPES[meta["unit"]] | None if optional else _UNIT_TYPES[meta["unit"]]
        bounds = meta["bounds"]
        inner = _without_none(tp) if optional else tp
        if typing.get_origin(inner) in (tuple, list) and bounds:  # bounds hold for each element
            tp, bounds = Annotated[tp, AfterValidator(_each_within(meta["bounds"]))], {}
        if f.default is not dataclasses.MISSING:
            default = Field(f.default, description=meta["doc"], **bounds)
        else:
            # the value itself (pydantic copies a mutable default per instance), so the schema shows it
            default = Field(f.default_factory(), description=meta["doc"], **bounds)
        fields[f.name] = (tp, default)
    for key, spec in (extra or {}).items():
        if key in fields:
            raise TypeError(f"{name}: {key!r} is a field of {cls.__name__} already")
        fields[key] = spec
    if base.model_fields:
        raise TypeError(f"{name}: the base {base.__name__} may not declare fields")
    model = create_model(name, __base__=base, __module__=module, **fields)
    model.__doc__ = doc or cls.__doc__
    model.__settings_class__ = cls  # what it was derived from: a config file need not repeat its defaults
    return model


def derived_from(model: type) -> type | None:
    """The settings dataclass ``model`` was derived from by :func:`config_model`, or None."""
    return getattr(model, "__settings_class__", None)


def _is_optional(tp: Any) -> bool:
    return typing.get_origin(tp) in (typing.Union, types.UnionType) and type(None) in typing.get_args(tp)


def _without_none(tp: Any) -> Any:
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    return args[0] if len(args) == 1 else typing.Union[tuple(args)]


def _each_within(bounds: dict[str, float]):
    def check(value: Any) -> Any:
        bad = out_of_bounds(value, bounds)
        if bad is not None:
            raise ValueError(f"each value must be {spell_bounds(bounds)}, got {bad}")
        return value

    return check


def settings_from(cls: type, config: StageConfig, **more: Any) -> Any:
    """``cls`` built from the fields of ``config`` that are its settings, plus ``more`` (its excluded
    fields). Lists become tuples where ``cls`` declares a tuple."""
    hints = typing.get_type_hints(cls)
    values: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.name in more:
            values[f.name] = more[f.name]
            continue
        if f.name not in type(config).model_fields:
            if f.name in {g.name for g in setting_fields(cls)}:
                raise TypeError(f"{type(config).__name__} has no {f.name!r}: was it derived from {cls.__name__}?")
            continue  # an excluded field keeps its default
        value = getattr(config, f.name)
        if typing.get_origin(hints[f.name]) is tuple and isinstance(value, list):
            value = tuple(value)
        values[f.name] = value
    return cls(**values)
