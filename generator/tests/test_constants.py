"""One source for the format's numbers: jetshape.model.constants, and the C header rendered from it."""
import re
from pathlib import Path

from jetshape.model import constants as C
from jetshape.emit import codegen
from jetshape.schedule import quantize
from jetshape.image import table

ROOT = Path(__file__).resolve().parents[2]
HEADER = ROOT / "firmware" / "jet_constants.h"


def test_committed_c_header_is_what_the_module_renders():
    assert HEADER.read_text() == codegen.render_constants_h(), (
        "firmware/jet_constants.h is stale: run "
        "`.venv/bin/python -m jetshape.emit.jet_constants firmware/jet_constants.h`")


def test_c_header_defines_every_number():
    defines = dict(re.findall(r"#define (JET_\w+) (0x[0-9A-F]+|\d+)u", HEADER.read_text()))
    value = {k: int(v, 0) for k, v in defines.items()}
    assert value["JET_MAX_TICK"] == C.MAX_TICK == 2**30 - 1
    assert value["JET_MAX_TICK"] + value["JET_LATE_SLACK"] == 2**31 - 1
    assert value["JET_TABLE_MAGIC"] == int.from_bytes(b"JETS", "big")
    for name, off, _ in C.HEADER_FIELDS:
        assert value[f"JET_TABLE_OFF_{name.upper()}"] == off
    assert value["JET_TABLE_DEFAULT_MAX_PAIRS"] == 16 * 16
    assert value["JET_AUTH_KEY_MIN_LEN"] == table.KEY_MIN_BYTES == 32
    table_list, resolve_list = HEADER.read_text().split("#define JET_RESOLVE_STATUS_LIST(X)")
    assert tuple(re.findall(r"^\s+X\((\w+)\)", table_list, re.M)) == C.STATUS_NAMES
    assert tuple(re.findall(r"^\s+X\((\w+)\)", resolve_list, re.M)) == C.RESOLVE_STATUS_NAMES


def test_resolve_statuses_are_the_documented_ones_with_their_numbers():
    """docs/resolve.md lists the re-solver statuses in enum order; the numbers never change."""
    doc = (ROOT / "docs" / "resolve.md").read_text()
    section = doc.split("## Statuses (`jet_resolve_status_t`)")[1].split("\n## ")[0]
    listed = re.findall(r"`(OK|E_[A-Z_]+)`", section)
    assert tuple(listed) == C.RESOLVE_STATUS_NAMES
    assert dict(zip(C.RESOLVE_STATUS_NAMES, range(12))) == {
        "OK": 0, "E_NULL": 1, "E_NOT_FINITE": 2, "E_ENVELOPE": 3, "E_ITERATIONS": 4, "E_NO_DESCENT": 5,
        "E_SINGULAR": 6, "E_ORDERING": 7, "E_DIVERGED": 8, "E_QUANTIZE": 9, "E_TABLE": 10, "E_SIZE": 11}


def test_store_statuses_keep_their_numbers():
    """Ground software decodes status numbers: a new status is appended, none renumbered.
    OK, E_NULL, then one status per rule of docs/table-format.md (rules 0..20, with
    9a-c and 18a-f: 28 statuses), then the store's."""
    assert len(C.VALIDATION_STATUSES) == 2 + 28
    assert {name: C.STATUS_NAMES.index(name) for name in C.STORE_STATUSES} == {
        "E_NOT_STAGED": 30, "E_BUSY": 31, "E_CORRUPT": 32, "E_NO_PREVIOUS": 33,
        "E_SCHEDULER": 34, "E_BUFFER": 35, "E_PERSIST": 36, "E_NO_ACTIVE": 37}


def test_header_fields_tile_the_header():
    at = 0
    for _, off, size in C.HEADER_FIELDS:
        assert off == at
        at += size
    assert at == C.HEADER_LEN == 48


def test_python_users_take_the_constants():
    assert quantize.MAX_TICK == table.CAP_MAX_DURATION == C.MAX_TICK
    assert table.CAP_MAX_PAIRS == C.CAP_MAX_PAIRS
    assert table.VALIDATION_STATUSES + table.STORE_STATUSES == C.STATUS_NAMES


def test_no_other_source_writes_the_tick_bound():
    """The bound, old or new, appears as a literal only in its one definition."""
    literal = re.compile(r"0x7FFFFFFF|2147483647|2147483648|0x3FFFFFFF|1073741823|1073741824|2\*\*3[01]", re.I)
    sources = [*ROOT.glob("firmware/**/*.[ch]"), *ROOT.glob("templates/*.j2"),
               *ROOT.glob("generator/jetshape/*.py"), *ROOT.glob("examples/**/*.c")]
    offenders = [str(p.relative_to(ROOT)) for p in sources
                 if p not in (HEADER, ROOT / "generator/jetshape/model/constants.py") and literal.search(p.read_text())]
    assert not offenders
