"""What an uplink file is, taken apart: a CCSDS packet stream, around a cFE table file, around a jetshape image.

Each layer is optional, in that order (what `uplink --format cfe-tbl --ccsds`
writes); the kinds are told apart by their first bytes (a packet header of
version 0, 'cFE1', 'JETS'). `inspect` is `table.inspect` of the image inside.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

from . import ccsds, cfe, table


@dataclass(frozen=True)
class Opened:
    layers: tuple  # ccsds.Stream and cfe.TableFile, outermost first
    image: bytes | None  # None when a layer was refused
    error: table.TableImageError | None


def unwrap(data: bytes) -> Opened:
    """The layers around the image and the image; a layer that breaks its rules ends it (``error``)."""
    layers = []
    try:
        if ccsds.is_stream(data):
            stream = ccsds.reassemble(data)
            layers.append(stream)
            data = stream.data
        if cfe.is_table_file(data):
            tbl = cfe.decode(data)
            layers.append(tbl)
            data = tbl.data
    except table.TableImageError as e:
        return Opened(tuple(layers), None, e)
    return Opened(tuple(layers), data, None)


def inspect(data: bytes, limits: table.OnboardLimits | None = None, active_version: int = 0,
            key: table.TableKey | None = None, cfe_table_name: str | None = None) -> tuple[tuple, table.Inspection]:
    """(layers, what `jetshape inspect` reports about the image inside them).

    A valid image in a cFE file for another spacecraft is E_CFE_SPACECRAFT.
    With `cfe_table_name` (the name registered on board) the file must be a
    cFE table file for that table, as Table Services requires.
    """
    opened = unwrap(data)
    files = [layer for layer in opened.layers if isinstance(layer, cfe.TableFile)]
    if opened.error is None and cfe_table_name is not None:
        if not files:
            opened = replace(opened, error=table.TableImageError(
                "E_CFE_CONTENT_TYPE", f"not a cFE table file; expected one for table {cfe_table_name}"))
        elif files[0].table_name != cfe_table_name:
            opened = replace(opened, error=table.TableImageError(
                "E_CFE_TABLE_NAME", f"a file for table {files[0].table_name}, expected {cfe_table_name}"))
    if opened.error is not None:
        e = opened.error
        return opened.layers, table.Inspection(e.status, e.message, limits is not None, None, None, None)
    found = table.inspect(opened.image, limits, active_version, key)
    for layer in files:
        if found.status == "OK" and found.image is not None and layer.spacecraft_id != found.image.spacecraft_id:
            found = replace(found, status="E_CFE_SPACECRAFT",
                            reason=f"the cFE header names spacecraft {layer.spacecraft_id}, the table "
                                   f"{found.image.spacecraft_id}")
    return opened.layers, found


def round_trips(written: bytes, image: bytes) -> bool:
    """`written` takes apart into exactly `image` (the uplink writer's self-check)."""
    opened = unwrap(written)
    return opened.error is None and opened.image == image
