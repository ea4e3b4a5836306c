"""Read a GGUF file's header (metadata and tensor shapes) without loading it, to check a model pair.

llama.cpp refuses an ``mmproj`` that does not fit the model with a bare
"failed to load mtmd context"; reading the two headers first lets the
plugin say what is wrong (not a CLIP projector, no vision tower, image
embeddings of the wrong width). Only the header is read, so this takes
milliseconds even for a 600 MB projector. Format: magic ``GGUF``, version,
tensor count, key/value count, the key/values, then one info record per
tensor (name, dims, type, offset); all little-endian.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

#: GGUF value types -> struct format of a scalar (8: string, 9: array are read apart).
_SCALARS = {0: "B", 1: "b", 2: "H", 3: "h", 4: "I", 5: "i", 6: "f", 7: "?", 10: "Q", 11: "q", 12: "d"}
_STRING, _ARRAY = 8, 9


class NotGGUF(ValueError):
    """The file is not a readable GGUF; ``str(exc)`` says why."""


@dataclass(frozen=True)
class GGUFHeader:
    """A GGUF file's metadata (arrays longer than 64 items are left out) and tensor shapes (ggml order)."""

    metadata: dict[str, Any]
    tensors: dict[str, tuple[int, ...]]  # name -> ne: ne[0] is the innermost (input) dimension

    @property
    def architecture(self) -> str:
        return str(self.metadata.get("general.architecture", ""))


def read_header(path: str | Path) -> GGUFHeader:
    with open(path, "rb") as f:
        if f.read(4) != b"GGUF":
            raise NotGGUF("it is not a GGUF file (no GGUF magic)")
        try:
            version, n_tensors, n_kv = struct.unpack("<IQQ", _read(f, 20))
            if version < 2:
                raise NotGGUF(f"GGUF version {version} is too old")
            metadata = {}
            for _ in range(n_kv):
                key = _string(f)
                metadata[key] = _value(f, struct.unpack("<I", _read(f, 4))[0])
            tensors = {}
            for _ in range(n_tensors):
                name = _string(f)
                (n_dims,) = struct.unpack("<I", _read(f, 4))
                tensors[name] = struct.unpack(f"<{n_dims}Q", _read(f, 8 * n_dims))
                _read(f, 12)  # ggml type (u32) and data offset (u64)
        except (struct.error, UnicodeDecodeError) as exc:
            raise NotGGUF(f"its GGUF header is corrupt ({exc})") from None
    return GGUFHeader(metadata, tensors)


def _read(f: BinaryIO, n: int) -> bytes:
    data = f.read(n)
    if len(data) != n:
        raise NotGGUF("the file ends inside its GGUF header (a partial download?)")
    return data


def _string(f: BinaryIO) -> str:
    (n,) = struct.unpack("<Q", _read(f, 8))
    return _read(f, n).decode("utf-8")


def _value(f: BinaryIO, kind: int) -> Any:
    if kind == _STRING:
        return _string(f)
    if kind == _ARRAY:
        item, n = struct.unpack("<IQ", _read(f, 12))
        values = [_value(f, item) for _ in range(n)]
        return values if n <= 64 else None  # token lists are not needed here
    if kind not in _SCALARS:
        raise NotGGUF(f"unknown GGUF value type {kind}")
    fmt = "<" + _SCALARS[kind]
    return struct.unpack(fmt, _read(f, struct.calcsize(fmt)))[0]
