"""Deliberately faulty table images: header fields the encoder derives, written over afterwards.

The production encoder (jetshape.image.table.encode) writes only images its own
fields can describe; the test vectors and the rule-order tests also need a
wrong magic, lengths, edge count, flags, reserved word or CRC. They are
written over the encoded bytes here, then the MAC (v2) and the CRC are
recomputed over the result, as an encoder that wrote those values would.
"""
from __future__ import annotations

from jetshape.model import constants as C
from jetshape.image import table as T

_SIZE = {name: size for name, _, size in C.HEADER_FIELDS}
# the fields of a TableImage are encoded as given; these only as a fault
FIELDS = ("magic", "header_len", "flags", "image_len", "edge_count", "reserved")


def encode_faulty(image: T.TableImage, key: T.TableKey | None = None, *, crc: int | None = None,
                  **fields: int) -> bytes:
    """``T.encode(image, key)`` with the header ``fields`` (names in FIELDS) set, and the trailer ``crc`` if given."""
    unknown = set(fields) - set(FIELDS)
    if unknown:
        raise TypeError(f"not a faulty-header field: {sorted(unknown)}")
    data = bytearray(T.encode(image, key))
    for name, value in fields.items():
        off, size = C.OFFSET[name], _SIZE[name]
        data[off:off + size] = value.to_bytes(size, "big")
    signed_len = C.HEADER_LEN + C.RECORD_LEN * len(image.edges)
    if image.format_major == T.FORMAT_V2:
        data[signed_len:signed_len + C.MAC_LEN] = key.mac(bytes(data[:signed_len]))
    trailer = crc if crc is not None else T.crc32(bytes(data[:-C.CRC_LEN]))
    data[-C.CRC_LEN:] = trailer.to_bytes(C.CRC_LEN, "big")
    return bytes(data)
