"""cFE table files (`uplink --format cfe-tbl`): the jetshape image as the data of a cFE `.tbl` file.

A cFE table file is the cFE FS header (CFE_FS_Header_t), the table header
(CFE_TBL_File_Hdr_t), both big-endian, then the table data. The layouts and
the checks `decode` applies are those of cFE's Table Services
(modules/tbl/fsw/src/cfe_tbl_load.c: CFE_TBL_ReadHeaders,
CFE_TBL_ValidateFileIsLoadable, CFE_TBL_LoadContentFromFile) with the
default mission configuration (docs/uplink.md). Nothing here loads numpy.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

from .table import U32_MAX, TableImageError

CONTENT_TYPE = 0x63464531  # 'cFE1', CFE_FS_FILE_CONTENT_ID
SUBTYPE_TBL_IMG = 8  # CFE_FS_SubType_TBL_IMG
DESCRIPTION_LEN = 32  # CFE_FS_HDR_DESC_MAX_LEN
FULL_NAME_LEN = 40  # CFE_MISSION_TBL_MAX_FULL_NAME_LEN
# Longest names cFE registers: an application name fits CFE_MISSION_MAX_API_LEN (20)
# and a table name CFE_MISSION_TBL_MAX_NAME_LENGTH (16), each with its NUL.
APP_NAME_MAX = 19
TABLE_NAME_MAX = 15

# (field, struct code) in declaration order; char arrays as "<n>s".
FS_HEADER_FIELDS = (
    ("ContentType", "I"), ("SubType", "I"), ("Length", "I"), ("SpacecraftID", "I"),
    ("ProcessorID", "I"), ("ApplicationID", "I"), ("TimeSeconds", "I"), ("TimeSubSeconds", "I"),
    ("Description", f"{DESCRIPTION_LEN}s"),
)
TBL_HEADER_FIELDS = (("Reserved", "I"), ("Offset", "I"), ("NumBytes", "I"), ("TableName", f"{FULL_NAME_LEN}s"))

_FS = struct.Struct(">" + "".join(code for _, code in FS_HEADER_FIELDS))
_TBL = struct.Struct(">" + "".join(code for _, code in TBL_HEADER_FIELDS))
FS_HEADER_LEN = _FS.size
TBL_HEADER_LEN = _TBL.size
DATA_OFFSET = FS_HEADER_LEN + TBL_HEADER_LEN


def layout(fields) -> dict[str, tuple[int, int]]:
    """{field: (offset, size)} of a header given as FS_HEADER_FIELDS or TBL_HEADER_FIELDS."""
    out, offset = {}, 0
    for name, code in fields:
        size = struct.calcsize(">" + code)
        out[name] = (offset, size)
        offset += size
    return out


def _printable(text: str) -> bool:
    return all(" " < c <= "~" for c in text)


def table_name_problem(name: str) -> str | None:
    """Why cFE would not load a table of this full name ("APP.TABLE"), or None."""
    app, dot, tbl = name.partition(".")
    if not dot or "." in tbl:
        return f"must be APP.TABLE with exactly one dot (got {name!r})"
    if not _printable(name):
        return f"must be printable ASCII without spaces (got {name!r})"
    if not 1 <= len(app) <= APP_NAME_MAX:
        return f"application name must be 1..{APP_NAME_MAX} characters (got {len(app)}: {app!r})"
    if not 1 <= len(tbl) <= TABLE_NAME_MAX:
        return f"table name after the dot must be 1..{TABLE_NAME_MAX} characters (got {len(tbl)}: {tbl!r})"
    return None


def description_problem(text: str) -> str | None:
    """Why this is not a description cFE keeps whole (printable ASCII, room for its NUL), or None."""
    if not all(" " <= c <= "~" for c in text):
        return f"must be printable ASCII (got {text!r})"
    if len(text) > DESCRIPTION_LEN - 1:
        return f"must be at most {DESCRIPTION_LEN - 1} characters (got {len(text)})"
    return None


@dataclass(frozen=True)
class TableFile:
    """The headers of a cFE table file and its table data (the jetshape image)."""

    table_name: str
    spacecraft_id: int
    processor_id: int
    application_id: int
    description: str
    data: bytes

    def summary_dict(self) -> dict:
        return {"kind": "cfe-tbl", "table_name": self.table_name, "spacecraft_id": self.spacecraft_id,
                "processor_id": self.processor_id, "application_id": self.application_id,
                "description": self.description, "data_bytes": len(self.data)}

    def summary(self) -> str:
        return (f"cFE table file {self.table_name}: spacecraft {self.spacecraft_id}, processor "
                f"{self.processor_id}, application {self.application_id}, \"{self.description}\", "
                f"{len(self.data)} bytes of table data")


def encode(f: TableFile) -> bytes:
    """The file's bytes; time stamps 0, so the same table gives the same file. ValueError on a bad field."""
    for name, problem in (("table_name", table_name_problem(f.table_name)),
                          ("description", description_problem(f.description))):
        if problem:
            raise ValueError(f"{name} {problem}")
    for name in ("spacecraft_id", "processor_id", "application_id"):
        value = getattr(f, name)
        if not 0 <= value <= U32_MAX:
            raise ValueError(f"{name} must be in 0..{U32_MAX} (got {value})")
    if not 1 <= len(f.data) <= U32_MAX:
        raise ValueError(f"table data must be 1..{U32_MAX} bytes (got {len(f.data)})")
    fs = _FS.pack(CONTENT_TYPE, SUBTYPE_TBL_IMG, FS_HEADER_LEN, f.spacecraft_id, f.processor_id,
                  f.application_id, 0, 0, f.description.encode("ascii"))
    tbl = _TBL.pack(0, 0, len(f.data), f.table_name.encode("ascii"))
    return fs + tbl + f.data


def is_table_file(data: bytes) -> bool:
    return len(data) >= 4 and int.from_bytes(data[:4], "big") == CONTENT_TYPE


def _text(raw: bytes) -> str | None:
    """A NUL-terminated field as text; None when it has no NUL or is not ASCII."""
    end = raw.find(b"\0")
    if end < 0:
        return None
    try:
        return raw[:end].decode("ascii")
    except UnicodeDecodeError:
        return None


def decode(data: bytes) -> TableFile:
    """The headers and data of a cFE table file; TableImageError names the first check cFE (or jetshape) fails.

    Besides cFE's load checks, a jetshape table is always loaded whole
    (offset 0) and the FS header's length field must be its size.
    """
    if len(data) < DATA_OFFSET:
        raise TableImageError("E_CFE_HEADER", f"{len(data)} bytes, shorter than the cFE FS and table headers "
                                              f"({DATA_OFFSET} bytes)")
    (content, subtype, length, scid, prid, appid, _, _, desc) = _FS.unpack_from(data, 0)
    (_, offset, num_bytes, raw_name) = _TBL.unpack_from(data, FS_HEADER_LEN)
    if content != CONTENT_TYPE:
        raise TableImageError("E_CFE_CONTENT_TYPE", f"content type {content:#010x}, expected {CONTENT_TYPE:#010x} ('cFE1')")
    if subtype != SUBTYPE_TBL_IMG:
        raise TableImageError("E_CFE_SUBTYPE", f"sub type {subtype}, expected {SUBTYPE_TBL_IMG} (table image)")
    if length != FS_HEADER_LEN:
        raise TableImageError("E_CFE_HEADER", f"FS header length field {length}, expected {FS_HEADER_LEN}")
    name = _text(raw_name[:FULL_NAME_LEN - 1] + b"\0")  # cFE forces the last byte to NUL
    problem = "is not ASCII" if name is None else table_name_problem(name)
    if problem:
        raise TableImageError("E_CFE_TABLE_NAME", f"table name {problem}")
    if offset != 0:
        raise TableImageError("E_CFE_OFFSET", f"load offset {offset}: a jetshape table is loaded whole (offset 0)")
    present = len(data) - DATA_OFFSET
    if num_bytes == 0 or num_bytes != present:
        raise TableImageError("E_CFE_SIZE", f"table header says {num_bytes} bytes of data, the file has {present}")
    description = _text(desc + b"\0") or ""
    return TableFile(name, scid, prid, appid, description, bytes(data[DATA_OFFSET:]))
