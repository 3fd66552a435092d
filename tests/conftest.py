"""Helpers shared by the tests of every package."""

import dataclasses
import inspect
import struct
import zipfile
from collections.abc import Callable
from pathlib import Path

import pytest
import torch

# one PyTorch thread in every test process (xdist workers import this file): results do not
# depend on the machine's core count, and two workers do not oversubscribe two cores
torch.set_num_threads(1)


class Damage:
    """Ways to damage a file's bytes, for tests of corrupt-file handling."""

    @staticmethod
    def flip(raw: bytes, at: int) -> bytes:
        """``raw`` with every bit of byte ``at`` inverted."""
        out = bytearray(raw)
        out[at] ^= 0xFF
        return bytes(out)

    @staticmethod
    def middle_of_largest_member(path: Path) -> int:
        """Offset of the middle byte of the largest member's compressed data in a zip file."""
        raw = path.read_bytes()
        with zipfile.ZipFile(path) as z:
            info = max(z.infolist(), key=lambda i: i.compress_size)
        name_len, extra_len = struct.unpack(
            "<HH", raw[info.header_offset + 26 : info.header_offset + 30]
        )
        return info.header_offset + 30 + name_len + extra_len + info.compress_size // 2


@pytest.fixture
def damage() -> type[Damage]:
    """The :class:`Damage` helpers."""
    return Damage


def assert_fields_documented(cls: type) -> None:
    """Every field of the dataclass ``cls`` has a docstring on one of the two lines after it."""
    source = inspect.getsource(cls)
    for f in dataclasses.fields(cls):
        after = source.split(f"    {f.name}:", 1)[1].split("\n", 3)
        assert any('"""' in line for line in after[1:3]), f.name


@pytest.fixture
def fields_documented() -> Callable[[type], None]:
    """:func:`assert_fields_documented`."""
    return assert_fields_documented
