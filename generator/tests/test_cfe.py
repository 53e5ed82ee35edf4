"""`uplink --format cfe-tbl`: the jetshape image as the data of a cFE table file.

The layout is held to cFE's own header definitions twice: always against the
numbers below, read from cFE v7.0.1's headers (modules/fs/config/
default_cfe_fs_filedef.h, modules/tbl/config/default_cfe_tbl_extern_typedefs.h,
modules/fs/fsw/inc/cfe_fs_interface_cfg.h, modules/tbl/fsw/inc/
cfe_tbl_interface_cfg.h, modules/core_api/fsw/inc/cfe_core_api_interface_cfg.h,
default mission configuration); and, when JETSHAPE_CFE_SOURCE names a cFE
source tree, by a C program compiled against those headers that reads a
file the writer made through cFE's structures.
"""
import json
import os
import shutil
import subprocess
import textwrap
from pathlib import Path

import pytest

from jetshape.image import cfe, table
from jetshape import cli
from jetshape.model import spec as spec_mod
from jetshape.schedule.quantize import quantize
from jetshape.solver.solve import solve
from jetshape_testing import vectors as V
from conftest import EXAMPLES, assert_uplink_refused

# cFE v7.0.1: CFE_FS_Header_t and CFE_TBL_File_Hdr_t, (offset, size) of every field.
CFE_FS_HEADER = {"ContentType": (0, 4), "SubType": (4, 4), "Length": (8, 4), "SpacecraftID": (12, 4),
                 "ProcessorID": (16, 4), "ApplicationID": (20, 4), "TimeSeconds": (24, 4),
                 "TimeSubSeconds": (28, 4), "Description": (32, 32)}
CFE_TBL_HEADER = {"Reserved": (0, 4), "Offset": (4, 4), "NumBytes": (8, 4), "TableName": (12, 40)}
SIZEOF_FS_HEADER, SIZEOF_TBL_HEADER = 64, 52
CFE_FS_FILE_CONTENT_ID = 0x63464531
CFE_FS_SUBTYPE_TBL_IMG = 8
CFE_MISSION_MAX_API_LEN, CFE_MISSION_TBL_MAX_NAME_LENGTH = 20, 16

IDS = ["--spacecraft-id", "7", "--table-id", "1", "--version", "3", "--thruster-config", "0x22"]


def test_layout_is_cfe_v7s():
    assert cfe.layout(cfe.FS_HEADER_FIELDS) == CFE_FS_HEADER
    assert cfe.layout(cfe.TBL_HEADER_FIELDS) == CFE_TBL_HEADER
    assert (cfe.FS_HEADER_LEN, cfe.TBL_HEADER_LEN) == (SIZEOF_FS_HEADER, SIZEOF_TBL_HEADER)
    assert cfe.DATA_OFFSET == SIZEOF_FS_HEADER + SIZEOF_TBL_HEADER
    assert (cfe.CONTENT_TYPE, cfe.SUBTYPE_TBL_IMG) == (CFE_FS_FILE_CONTENT_ID, CFE_FS_SUBTYPE_TBL_IMG)
    assert (cfe.APP_NAME_MAX, cfe.TABLE_NAME_MAX) == (CFE_MISSION_MAX_API_LEN - 1, CFE_MISSION_TBL_MAX_NAME_LENGTH - 1)


def _field(data: bytes, base: int, layout: dict, name: str):
    off, size = layout[name]
    raw = data[base + off:base + off + size]
    return int.from_bytes(raw, "big") if size == 4 else raw


def _valid_image() -> bytes:
    L = V.LIMITS
    return table.encode(table.TableImage(spacecraft_id=L.spacecraft_id, table_id=L.table_id, version=V.FLOOR + 1,
                                         thruster_config_id=L.thruster_config_id, tick_rate_hz=L.tick_rate_hz,
                                         edges=V.VALID_EDGES))


def _file(data: bytes, **kw) -> bytes:
    fields = dict(table_name="JET_APP.SWITCH", spacecraft_id=V.LIMITS.spacecraft_id, processor_id=2,
                  application_id=0x10003, description="robust order 2")
    fields.update(kw)
    return cfe.encode(cfe.TableFile(data=data, **fields))


def test_file_fields_are_where_cfe_reads_them():
    image = _valid_image()
    data = _file(image)
    tb = SIZEOF_FS_HEADER  # the table header follows the FS header
    assert data[:4] == b"cFE1"
    got = {n: _field(data, 0, CFE_FS_HEADER, n) for n in CFE_FS_HEADER}
    assert got == {"ContentType": CFE_FS_FILE_CONTENT_ID, "SubType": 8, "Length": 64,
                   "SpacecraftID": V.LIMITS.spacecraft_id, "ProcessorID": 2, "ApplicationID": 0x10003,
                   "TimeSeconds": 0, "TimeSubSeconds": 0, "Description": b"robust order 2".ljust(32, b"\0")}
    got = {n: _field(data, tb, CFE_TBL_HEADER, n) for n in CFE_TBL_HEADER}
    assert got == {"Reserved": 0, "Offset": 0, "NumBytes": len(image),
                   "TableName": b"JET_APP.SWITCH".ljust(40, b"\0")}
    assert data[tb + SIZEOF_TBL_HEADER:] == image
    assert _file(image) == data  # no time stamp: the same table makes the same file


def test_payload_passes_the_c_on_board_validator(c_tool, tmp_path):
    """The bytes cFE Table Services hands the application (NumBytes from the data offset) pass jet_table."""
    data = _file(_valid_image())
    num_bytes = _field(data, SIZEOF_FS_HEADER, CFE_TBL_HEADER, "NumBytes")
    payload = tmp_path / "payload.bin"
    payload.write_bytes(data[SIZEOF_FS_HEADER + SIZEOF_TBL_HEADER:][:num_bytes])
    bad = tmp_path / "bad.bin"
    bad.write_bytes(data[SIZEOF_FS_HEADER + SIZEOF_TBL_HEADER - 1:][:num_bytes])  # one byte off
    assert c_tool.run("validate", V.FLOOR, payload, bad).split() == ["OK", "E_MAGIC"]


@pytest.mark.parametrize("name, problem", [
    ("NODOT", "exactly one dot"), ("A.B.C", "exactly one dot"), (".TBL", "application name"),
    ("APP.", "table name"), ("A" * 20 + ".T", "application name"), ("APP." + "T" * 16, "table name"),
    ("MY APP.T", "printable"), ("APP.T\u00e9", "printable"),
])
def test_bad_table_names_are_refused(name, problem):
    assert problem in cfe.table_name_problem(name)
    with pytest.raises(ValueError, match="table_name"):
        _file(b"x", table_name=name)


def test_the_longest_names_cfe_registers_are_accepted():
    name = "A" * (CFE_MISSION_MAX_API_LEN - 1) + "." + "T" * (CFE_MISSION_TBL_MAX_NAME_LENGTH - 1)
    assert cfe.table_name_problem(name) is None
    assert cfe.decode(_file(b"x", table_name=name)).table_name == name
    assert cfe.description_problem("d" * 31) is None and "at most 31" in cfe.description_problem("d" * 32)


def _patched(data: bytes, base: int, layout: dict, name: str, value: int) -> bytes:
    off, size = layout[name]
    out = bytearray(data)
    out[base + off:base + off + size] = value.to_bytes(size, "big")
    return bytes(out)


def _bad_files():
    good = _file(_valid_image())
    fs, tb = (0, CFE_FS_HEADER), (SIZEOF_FS_HEADER, CFE_TBL_HEADER)
    name_off = SIZEOF_FS_HEADER + CFE_TBL_HEADER["TableName"][0]
    return [
        ("short", good[:115], "E_CFE_HEADER"),
        # not 'cFE1': not taken for a cFE file, so inspect reads it as an image
        ("content type", _patched(good, *fs, "ContentType", 0x63464532), "E_CFE_CONTENT_TYPE", "E_MAGIC"),
        ("sub type", _patched(good, *fs, "SubType", 9), "E_CFE_SUBTYPE"),
        ("length", _patched(good, *fs, "Length", 60), "E_CFE_HEADER"),
        ("name", good[:name_off] + b"NODOT".ljust(40, b"\0") + good[name_off + 40:], "E_CFE_TABLE_NAME"),
        ("offset", _patched(good, *tb, "Offset", 4), "E_CFE_OFFSET"),
        ("zero bytes", _patched(good, *tb, "NumBytes", 0), "E_CFE_SIZE"),
        ("truncated", good[:-1], "E_CFE_SIZE"),
        ("extra byte", good + b"\0", "E_CFE_SIZE"),
    ]


_BAD_FILES = [b if len(b) == 4 else (*b, b[2]) for b in _bad_files()]  # (what, data, status, what inspect says)


@pytest.mark.parametrize("what, data, status, shown", _BAD_FILES, ids=[b[0] for b in _BAD_FILES])
def test_inspect_refuses_a_file_cfe_would_not_load(tmp_path, capsys, what, data, status, shown):
    with pytest.raises(table.TableImageError) as e:
        cfe.decode(data)
    assert e.value.status == status
    f = tmp_path / "t.tbl"
    f.write_bytes(data)
    assert cli.main(["inspect", str(f), "--json"]) == 3
    assert json.loads(capsys.readouterr().out)["status"] == shown


def test_a_name_without_its_nul_is_read_as_cfe_reads_it():
    """cFE forces the field's last byte to NUL: 40 characters read as 39, here a 19-character table name."""
    good = _file(b"x")
    off = SIZEOF_FS_HEADER + CFE_TBL_HEADER["TableName"][0]
    data = good[:off] + b"A" * 19 + b"." + b"T" * 15 + b"X" * 5 + good[off + 40:]
    with pytest.raises(table.TableImageError, match=r"1\.\.15 characters \(got 19"):
        cfe.decode(data)


@pytest.fixture(scope="module")
def cfe_upload(tmp_path_factory):
    """`uplink --format cfe-tbl` of the paper's robust case 1, and its limits."""
    d = tmp_path_factory.mktemp("cfe")
    out, limits = d / "t.tbl", d / "limits.json"
    assert cli.main(["uplink", str(EXAMPLES / "paper_case1_robust.toml"), "-o", str(out), "--limits-out",
                     str(limits), *IDS, "--format", "cfe-tbl", "--cfe-table-name", "JET_APP.SWITCH",
                     "--cfe-processor-id", "2", "--cfe-application-id", "5", "--cfe-description", "case 1"]) == 0
    return out, limits


def test_uplink_cfe_tbl_carries_the_validated_image(cfe_upload, capsys):
    out, limits = cfe_upload
    data = out.read_bytes()
    f = cfe.decode(data)
    assert (f.table_name, f.spacecraft_id, f.processor_id, f.application_id, f.description) == \
        ("JET_APP.SWITCH", 7, 2, 5, "case 1")
    spec = spec_mod.load(EXAMPLES / "paper_case1_robust.toml")
    schedule = quantize(spec, solve(spec))
    assert table.decode(f.data).edges == tuple(zip(schedule.ticks, schedule.masks))
    lim = table.load_limits(limits)
    assert table.validate(f.data, lim, 0) == "OK"
    capsys.readouterr()
    assert cli.main(["inspect", str(out), "--limits", str(limits), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["status"] == "OK"
    assert report["layers"] == [{"kind": "cfe-tbl", "table_name": "JET_APP.SWITCH", "spacecraft_id": 7,
                                 "processor_id": 2, "application_id": 5, "description": "case 1",
                                 "data_bytes": len(f.data)}]


def test_inspect_refuses_a_cfe_header_for_another_spacecraft(cfe_upload, tmp_path, capsys):
    data = _patched(cfe_upload[0].read_bytes(), 0, CFE_FS_HEADER, "SpacecraftID", 8)
    f = tmp_path / "other.tbl"
    f.write_bytes(data)
    assert cli.main(["inspect", str(f)]) == 3
    assert "E_CFE_SPACECRAFT: the cFE header names spacecraft 8, the table 7" in capsys.readouterr().out


@pytest.mark.parametrize("bad, message", [
    (["--format", "cfe-tbl", "--cfe-table-name", "NODOT"], "--cfe-table-name: must be APP.TABLE"),
    (["--format", "cfe-tbl", "--cfe-table-name", "APP." + "T" * 16], "table name after the dot must be 1..15"),
    (["--format", "cfe-tbl"], "--cfe-table-name: is required with --format cfe-tbl"),
    (["--cfe-table-name", "APP.T"], "--cfe-table-name: goes with --format cfe-tbl"),
    (["--format", "cfe-tbl", "--cfe-table-name", "APP.T", "--cfe-processor-id", "-1"], "--cfe-processor-id"),
    (["--format", "cfe-tbl", "--cfe-table-name", "APP.T", "--cfe-description", "d" * 32], "at most 31"),
    (["--format", "tbl"], "invalid choice"),
])
def test_bad_cfe_options_exit_2_before_the_solve_and_write_nothing(tmp_path, capsys, bad, message):
    assert_uplink_refused(tmp_path, capsys, bad, message)


# --------------------------------------------------------------------------
# Against cFE's own headers, compiled
# --------------------------------------------------------------------------

# What cFE's build generates to select the default configuration, and the
# OSAL types its headers use: the glue the headers need to compile alone.
_SHIMS = {
    "common_types.h": "#include <stdint.h>\ntypedef uint8_t uint8;\ntypedef uint16_t uint16;\n"
                      "typedef uint32_t uint32;\ntypedef int32_t int32;\n",
    "cfe_mission_cfg.h": '#include "cfe_core_api_interface_cfg.h"\n#include "cfe_fs_interface_cfg.h"\n'
                         '#include "cfe_tbl_interface_cfg.h"\n',
    "cfe_core_api_interface_cfg_values.h": '#include "default_cfe_core_api_interface_cfg_values.h"\n',
    "cfe_fs_interface_cfg_values.h": '#include "default_cfe_fs_interface_cfg_values.h"\n',
    "cfe_tbl_interface_cfg_values.h": '#include "default_cfe_tbl_interface_cfg_values.h"\n',
    "cfe_fs_filedef.h": '#include "default_cfe_fs_filedef.h"\n',
    "cfe_fs_extern_typedefs.h": '#include "default_cfe_fs_extern_typedefs.h"\n',
    "cfe_es_extern_typedefs.h": "#define CFE_RESOURCEID_BASE_TYPE uint32\n",
}
_CFE_INCLUDES = ["modules/core_api/fsw/inc", "modules/core_api/config", "modules/fs/fsw/inc", "modules/fs/config",
                 "modules/tbl/fsw/inc", "modules/tbl/config"]


def _layout_program() -> str:
    """Prints offsetof/sizeof of every field the writer knows, then reads a file through cFE's structure."""
    lines = []
    for struct_name, member, fields in (("CFE_FS_Header_t", "Std", cfe.FS_HEADER_FIELDS),
                                        ("CFE_TBL_File_Hdr_t", "Tbl", cfe.TBL_HEADER_FIELDS)):
        for name, _ in fields:
            lines.append(f'printf("{struct_name}.{name} %zu %zu\\n", offsetof({struct_name}, {name}), '
                         f'sizeof(((const {struct_name} *)0)->{name}));')
            kind = "s" if name in ("Description", "TableName") else "u"
            value = f"h.{member}.{name}" if kind == "s" else f"(unsigned long)be32(&h.{member}.{name})"
            lines.append(f'printf("file.{name} %{"s" if kind == "s" else "lu"}\\n", {value});')
        lines.append(f'printf("sizeof.{struct_name} %zu\\n", sizeof({struct_name}));')
    body = "\n    ".join(lines)
    return textwrap.dedent("""\
        #include <stddef.h>
        #include <stdio.h>
        #include <string.h>
        #include "default_cfe_tbl_extern_typedefs.h"

        /* The file is big-endian; read a field as cFE's byte swap would on any host. */
        static uint32 be32(const uint32 *field)
        {
            const unsigned char *b = (const unsigned char *)field;
            return ((uint32)b[0] << 24) | ((uint32)b[1] << 16) | ((uint32)b[2] << 8) | (uint32)b[3];
        }

        int main(int argc, char **argv)
        {
            CFE_TBL_CombinedFileHdr_t h;
            FILE *f;
            if (argc != 2 || (f = fopen(argv[1], "rb")) == NULL || fread(&h, sizeof h, 1, f) != 1) {
                return 2;
            }
            fclose(f);
            h.Std.Description[sizeof h.Std.Description - 1] = '\\0';
            h.Tbl.TableName[sizeof h.Tbl.TableName - 1] = '\\0';
            BODY
            printf("offsetof.Tbl %zu\\n", offsetof(CFE_TBL_CombinedFileHdr_t, Tbl));
            printf("sizeof.CFE_TBL_CombinedFileHdr_t %zu\\n", sizeof(CFE_TBL_CombinedFileHdr_t));
            printf("const.CFE_FS_FILE_CONTENT_ID %lu\\n", (unsigned long)CFE_FS_FILE_CONTENT_ID);
            printf("const.CFE_FS_SubType_TBL_IMG %d\\n", (int)CFE_FS_SubType_TBL_IMG);
            printf("const.CFE_MISSION_MAX_API_LEN %d\\n", (int)CFE_MISSION_MAX_API_LEN);
            printf("const.CFE_MISSION_TBL_MAX_NAME_LENGTH %d\\n", (int)CFE_MISSION_TBL_MAX_NAME_LENGTH);
            return 0;
        }
        """).replace("BODY", body)


@pytest.mark.cfe_source
def test_writer_matches_cfe_headers_compiled(tmp_path):
    source = Path(os.environ["JETSHAPE_CFE_SOURCE"])
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    assert cc, "no C compiler"
    for name, text in _SHIMS.items():
        (tmp_path / name).write_text(text)
    (tmp_path / "layout.c").write_text(_layout_program())
    includes = [f"-I{tmp_path}"] + [f"-I{source / d}" for d in _CFE_INCLUDES]
    build = subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", *includes, str(tmp_path / "layout.c"),
                            "-o", str(tmp_path / "layout")], capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    image = _valid_image()
    written = tmp_path / "t.tbl"
    written.write_bytes(_file(image, table_name="JET_APP.SWITCH", processor_id=2, application_id=0x10003,
                              description="robust order 2"))
    out = subprocess.run([str(tmp_path / "layout"), str(written)], capture_output=True, text=True, check=True).stdout
    got = dict(line.split(" ", 1) for line in out.splitlines())
    for struct_name, fields in (("CFE_FS_Header_t", cfe.FS_HEADER_FIELDS), ("CFE_TBL_File_Hdr_t", cfe.TBL_HEADER_FIELDS)):
        for name, (off, size) in cfe.layout(fields).items():
            assert got[f"{struct_name}.{name}"] == f"{off} {size}", (struct_name, name)
    assert got["sizeof.CFE_FS_Header_t"] == str(cfe.FS_HEADER_LEN)
    assert got["sizeof.CFE_TBL_File_Hdr_t"] == str(cfe.TBL_HEADER_LEN)
    assert (got["offsetof.Tbl"], got["sizeof.CFE_TBL_CombinedFileHdr_t"]) == (str(cfe.FS_HEADER_LEN), str(cfe.DATA_OFFSET))
    assert got["const.CFE_FS_FILE_CONTENT_ID"] == str(cfe.CONTENT_TYPE)
    assert got["const.CFE_FS_SubType_TBL_IMG"] == str(cfe.SUBTYPE_TBL_IMG)
    assert int(got["const.CFE_MISSION_MAX_API_LEN"]) - 1 == cfe.APP_NAME_MAX
    assert int(got["const.CFE_MISSION_TBL_MAX_NAME_LENGTH"]) - 1 == cfe.TABLE_NAME_MAX
    # the file as cFE's structure reads it
    assert {k: v for k, v in got.items() if k.startswith("file.")} == {
        "file.ContentType": str(0x63464531), "file.SubType": "8", "file.Length": "64",
        "file.SpacecraftID": str(V.LIMITS.spacecraft_id), "file.ProcessorID": "2",
        "file.ApplicationID": str(0x10003), "file.TimeSeconds": "0", "file.TimeSubSeconds": "0",
        "file.Description": "robust order 2", "file.Reserved": "0", "file.Offset": "0",
        "file.NumBytes": str(len(image)), "file.TableName": "JET_APP.SWITCH"}


def test_inspect_checks_the_registered_table_name(cfe_upload, capsys):
    out, limits = cfe_upload
    cases = [(["--cfe-table-name", "JET_APP.SWITCH"], 0, "status             OK"),
             (["--cfe-table-name", "JET_APP.OTHER"], 3, "E_CFE_TABLE_NAME: a file for table JET_APP.SWITCH, expected JET_APP.OTHER")]
    for options, code, shown in cases:
        assert cli.main(["inspect", str(out), "--limits", str(limits), *options]) == code
        assert shown in capsys.readouterr().out


def test_inspect_with_a_table_name_refuses_a_bare_image(tmp_path, capsys):
    f = tmp_path / "t.bin"
    f.write_bytes(_valid_image())
    assert cli.main(["inspect", str(f), "--cfe-table-name", "JET_APP.SWITCH"]) == 3
    assert "E_CFE_CONTENT_TYPE: not a cFE table file; expected one for table JET_APP.SWITCH" in capsys.readouterr().out
    assert cli.main(["inspect", str(f)]) == 0
    with pytest.raises(SystemExit) as e:
        cli.main(["inspect", str(f), "--cfe-table-name", "NODOT"])
    assert e.value.code == 2
