"""Flash: the bytes the generated re-solver's data occupies on the flight processor (onboard.max_table_bytes).

Measured, not estimated: `<prefix>_resolve.c` and `<prefix>_resolve_casadi.c`
are compiled as the flight build compiles them (-Os for the Cortex-M4F with
arm-none-eabi-gcc; the host's cc where that is not installed, and the
manifest says which), every function and constant in a section of its own,
and arm-none-eabi-size (or size) lists those sections. The budget counts

  start table   the starts, their structures and each cell's first start;
  structures    each switch structure's CasADi functions (code and constants);
  shared        CasADi's sparsity patterns and helpers the structures share;
  descriptors   the rest of <prefix>_resolve.c: the structures' sizes,
                function pointers and transitions, the envelope and the
                model struct that jet_onboard.c reads.

Flash is every code, constant and initialised-data section (.text, .rodata,
.data); .bss is RAM.

The driver (firmware/jet_onboard.c: start-cell pick, Newton, quantizer) is
not data and is the same for every spec; bench/size measures the runtime's.
"""
from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from . import cc
from ..util import resources
from ..util.errors import EnvelopeError

ARM_CPU = ("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16")
START_TABLE = ("start", "start_structure", "cell_first", "node")  # <prefix>_resolve_<name>: resolve.c.j2's start table
# A CasADi entry point of structure k, <prefix>_rs<k>_<what>, and the body it returns (casadi_f<n>).
_WRAPPER = re.compile(r"int (\w+?_rs(\d+)_\w+)\([^)]*\)\s*\{\s*return (\w+)\(", re.S)


@dataclass(frozen=True)
class Footprint:
    start_table: int  # bytes
    structures: tuple[int, ...]  # bytes per switch structure, in the start table's order
    shared: int  # bytes of CasADi's constants and helpers no one structure owns
    descriptors: int  # bytes of the rest of <prefix>_resolve.c (structures, transitions, envelope, model)
    starts: int
    measured_by: str  # the compiler and flags

    @property
    def total(self) -> int:
        return self.start_table + sum(self.structures) + self.shared + self.descriptors

    def as_dict(self) -> dict:
        return {"total_bytes": self.total, "start_table_bytes": self.start_table,
                "structure_bytes": list(self.structures), "shared_bytes": self.shared,
                "descriptor_bytes": self.descriptors,
                "starts": self.starts, "measured_by": self.measured_by}


def tools() -> tuple[list[str], str]:
    """(compiler command with the target flags, size tool): the Cortex-M4F's when installed."""
    if shutil.which("arm-none-eabi-gcc") and shutil.which("arm-none-eabi-size"):
        return ["arm-none-eabi-gcc", *ARM_CPU], "arm-none-eabi-size"
    size = shutil.which("size")
    if not size:
        raise EnvelopeError("onboard.max_table_bytes: no size tool (arm-none-eabi-size or size) to measure the re-solver")
    return [cc.compiler()], size


def section_sizes(size_tool: str, obj: Path) -> dict[str, int]:
    """section name -> bytes, as `size -A` lists them."""
    run = subprocess.run([size_tool, "-A", str(obj)], capture_output=True, text=True, check=True)
    out = {}
    for line in run.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            out[parts[0]] = out.get(parts[0], 0) + int(parts[1])
    return out


def in_flash(section: str) -> bool:
    return section.startswith((".text", ".rodata", ".data"))


def _symbol(section: str) -> str | None:
    """The function or object a -ffunction-sections / -fdata-sections section holds."""
    m = re.match(r"\.(?:text|rodata|data|data\.rel\.ro(?:\.local)?)\.(\w+)$", section)
    return m.group(1) if m else None


def measure(files: dict[str, bytes], prefix: str, n_structures: int, n_starts: int) -> Footprint:
    cc, size_tool = tools()
    casadi_c = files[f"{prefix}_resolve_casadi.c"].decode()
    owner = {}  # symbol -> structure
    for name, k, body in _WRAPPER.findall(casadi_c):
        # casadi_f<n> is a macro for <prefix>_rs_f<n> (CasADi's prefix option, resolve_codegen.casadi_sources)
        owner[name] = owner[re.sub(r"^casadi_", f"{prefix}_rs_", body)] = int(k)
    with tempfile.TemporaryDirectory(prefix="jetshape-flash-") as d:
        d = Path(d)
        for name, data in files.items():
            if name.endswith((".c", ".h")):
                (d / name).write_bytes(data)
        sizes = {}
        for src in (f"{prefix}_resolve.c", f"{prefix}_resolve_casadi.c"):
            obj = d / (src + ".o")
            run = subprocess.run([*cc, "-std=c99", "-Os", "-ffunction-sections", "-fdata-sections",
                                  f"-I{resources.runtime_dir()}", f"-I{d}", "-c", str(d / src), "-o", str(obj)],
                                 capture_output=True, text=True)
            if run.returncode != 0:
                raise EnvelopeError(f"onboard.max_table_bytes: the re-solver did not compile to be measured: "
                                    f"{run.stderr.strip()}")
            sizes[src] = section_sizes(size_tool, obj)
    resolve = {_symbol(sec): n for sec, n in sizes[f"{prefix}_resolve.c"].items() if in_flash(sec)}
    start = sum(resolve.get(f"{prefix}_resolve_{t}", 0) for t in START_TABLE)
    descriptors = sum(resolve.values()) - start
    per = [0] * n_structures
    shared = 0
    for sec, n in sizes[f"{prefix}_resolve_casadi.c"].items():
        if not in_flash(sec):
            continue
        k = owner.get(_symbol(sec))
        if k is None:
            shared += n
        else:
            per[k] += n
    return Footprint(start, tuple(per), shared, descriptors, n_starts, " ".join([Path(cc[0]).name, *cc[1:], "-Os"]))
