"""core.proto_enums: an algorithm's int becomes the contract's enum value, or fails naming the enum."""

from __future__ import annotations

import pytest

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.proto_enums import enum_value


def test_a_defined_number_is_that_value() -> None:
    assert enum_value(domain_pb2.CaptureSurface, 3) == domain_pb2.CAPTURE_SURFACE_LEFT_SIDE
    assert enum_value(common_pb2.ObjectClass, 0) == common_pb2.OBJECT_CLASS_UNSPECIFIED


def test_an_undefined_number_names_the_enum() -> None:
    with pytest.raises(ValueError, match=r"99 is no value of bridgeinspect\.common\.v1\.CaptureSurface"):
        enum_value(domain_pb2.CaptureSurface, 99)
