"""Plain ints of algorithm code as values of a generated protobuf enum, checked against the contract.

Algorithm modules hold enum numbers as ints (they import no generated code); the responses layer turns them into
the contract's enum type here, so mypy sees the field's type and a number the contract does not define fails
where it is made, not in a reader's `Enum.Name()` later.
"""

from __future__ import annotations

from typing import Any, Protocol, TypeVar, cast

E = TypeVar("E", bound=int)


class _GeneratedEnum(Protocol):
    """A generated enum at run time: an EnumTypeWrapper instance with the enum's descriptor (its .pyi stub
    declares a class instead, which is what callers pass)."""

    DESCRIPTOR: Any  # google.protobuf.descriptor.EnumDescriptor (protobuf ships no type information)


def enum_value(enum: type[E], number: int) -> E:
    """`number` as a value of `enum` (e.g. `domain_pb2.CaptureSurface`); ValueError when the enum has none."""
    values = cast(_GeneratedEnum, enum).DESCRIPTOR.values_by_number
    if number not in values:
        raise ValueError(f"{number} is no value of {cast(_GeneratedEnum, enum).DESCRIPTOR.full_name}")
    return cast(E, number)
