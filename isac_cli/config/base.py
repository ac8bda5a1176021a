"""Shared pydantic base: unknown keys are errors, floats must be finite, a boolean is not a number."""

from __future__ import annotations

import functools
import types
import typing
from typing import Annotated, Any, ClassVar

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_serializer, model_validator

# allow_inf_nan=False: NaN or inf in any float field is a manifest error, never a silent run.
FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
Vec3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]


@functools.lru_cache(maxsize=None)
def _takes_number(annotation) -> bool:
    """Whether a field's annotation admits ``int`` or ``float`` but not ``bool`` (``int``, ``Seed``,
    ``FiniteFloat``, ``Optional[int]``, ``list[int]``, ``Vec3`` ...): YAML's ``true`` is then a mistake."""
    if annotation is bool:
        return False
    if annotation in (int, float):
        return True
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin is Annotated:
        return _takes_number(args[0])
    if origin in (typing.Union, types.UnionType):
        return bool not in args and any(_takes_number(a) for a in args)
    if origin in (list, tuple):
        return any(_takes_number(a) for a in args if a is not Ellipsis)
    return False


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _no_boolean_for_a_number(cls, data):
        """pydantic's lax mode reads ``true`` as 1 for a numeric field (``num_cpi: true`` would be
        one CPI, ``position_m: [true, 0, 10]`` x = 1 m): a boolean where a field takes numbers is
        an error naming the field."""
        if isinstance(data, dict):
            for name, f in cls.model_fields.items():
                v = data.get(f.alias or name)
                items = v if isinstance(v, (list, tuple)) else (v,)
                if any(isinstance(x, bool) for x in items) and _takes_number(f.annotation):
                    raise FieldError(name, v, "a number, not a boolean")
        return data


class KeyNeutral(Strict):
    """A model whose ``key_neutral_fields`` are left out of its dump while at their default.

    A field added after artifacts were keyed is listed here, so a configuration that does not
    use it keeps its stage keys (and cached artifacts).
    """

    key_neutral_fields: ClassVar[tuple[str, ...]] = ()

    @model_serializer(mode="wrap")
    def _omit_key_neutral_defaults(self, handler):
        out = handler(self)
        if isinstance(out, dict):
            for name in self.key_neutral_fields:
                if name in out and out[name] == type(self).model_fields[name].default:
                    del out[name]
        return out


class FieldError(ValueError):
    """A model validator's error about one field, so the manifest error names that field.

    ``loc`` is the dotted path relative to the model raising it (``"ues.1.comb_offset"``),
    ``value`` the offending value, ``expected`` what would be accepted. The manifest loader
    (``isac_cli.campaign.manifest``) prefixes the model's own position in the manifest.
    """

    def __init__(self, loc: str, value: Any, expected: str):
        self.loc, self.value, self.expected = loc, value, expected
        super().__init__(f"{loc}: got {value!r}; expected {expected}")


def _seed(v: int) -> int:
    if not 0 <= v < 2**32:
        raise FieldError("", v, "a seed 0 <= s < 2**32 (numpy SeedSequence takes non-negative integers)")
    return v


# numpy.random.SeedSequence takes non-negative integers; 32 bits is what a manifest states
Seed = Annotated[int, AfterValidator(_seed)]
