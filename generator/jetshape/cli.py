"""jetshape command line: one subcommand per pipeline product.

This module is the only one that parses arguments, prints for the user and
chooses exit statuses; it imports the pipeline stages, never the reverse.
Each command imports its stages when it runs, so a command loads only what
it needs: `inspect` and `--version` never load CasADi, numpy or Jinja2.

Each command provides `add_parser(subparsers)` and `run(args) -> int`.
Exit status: 0 done; 2 bad spec, usage, input or output path (also `report`
without matplotlib, standard output full or closed, a --scheduler that cannot
run the work); 3 a required check failed (a quantized schedule above its figure
limits, or an invalid table image); 4 no shippable solution: none passed the
independent checks, or the best one is not certified time-optimal (or is
slower than the LP bound) and --allow-uncertified was not given (for
`sweep`: some grid point, after every point was written and listed); 130 and
143 (128 + SIGINT, SIGTERM) when stopped; 141 (128 + SIGPIPE) when the reader
of standard output went away (e.g. `| head`). main() turns each into one line
on stderr, never a traceback, and no output is half written (outputs.py).
Every command checks its output paths (outputs.py) before it solves anything.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib.util
import json
import math
import os
import signal
import sys
import warnings
from pathlib import Path

from .util import blas, inputs, outputs, progress, signals
from .image import table
from .util.errors import ClusterError, EnvelopeError, NoSolution, OutputError, QualityError, SpecDeprecation, SpecError, UsageError
from .util.signals import Terminated

EXIT_SPEC = 2
EXIT_CHECK = 3
EXIT_NO_SOLUTION = 4
EXIT_PIPE = 128 + signal.SIGPIPE

U32 = "a u32 (0 .. 4294967295)"


EXIT_CODES = f"""exit status:
  0    done
  {EXIT_SPEC}    bad spec, usage, input or output path, standard output full or closed, a
       --scheduler that cannot run the work (nothing written)
  {EXIT_CHECK}    a required check failed: a quantized schedule above its [timing] limits, an
       invalid table image, an [onboard] envelope not verified
  {EXIT_NO_SOLUTION}    no shippable solution: none passed the independent checks, or the best is not
       certified time-optimal or is above the LP bound (see --allow-uncertified)
  130  stopped by SIGINT (Ctrl-C), 143 by SIGTERM (nothing half written)
  {EXIT_PIPE}  the reader of standard output went away (e.g. | head)"""


class _Parser(argparse.ArgumentParser):
    """Usage errors exit 2; every command's --help ends with the exit statuses."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("epilog", EXIT_CODES)
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):
        self.print_usage(sys.stderr)
        print(f"jetshape: error: {message}", file=sys.stderr)
        sys.exit(EXIT_SPEC)


def _u32(text: str) -> int:
    value = int(text, 0)
    if not 0 <= value <= table.U32_MAX:
        raise argparse.ArgumentTypeError(f"must be {U32} (got {text})")
    return value


def warn_uncertified(solution) -> None:
    bar = "!" * 72
    print(f"{bar}\nWARNING (--allow-uncertified): {solution.refusal()}\n{bar}", file=sys.stderr)


def add_solve_options(s) -> None:
    """The options of every command that solves a spec."""
    s.add_argument("--allow-uncertified", action="store_true",
                   help="go on (with a loud warning) when the solution is not certified time-optimal or is slower than"
                        " the LP bound; without it such a solution exits 4 and nothing is written")
    s.add_argument("--no-bound", action="store_true",
                   help="skip the LP bound on the least time when the paper's structure certifies (as solver.bound = false)")


def certified_solution(args):
    """Load and solve args.spec; NoSolution (exit 4) unless it ships or --allow-uncertified is given."""
    from .solver.solve import solve
    from .model.spec import load

    solution = solve(load(args.spec), bound=False if args.no_bound else None)
    if not solution.shippable:
        if not args.allow_uncertified:
            raise NoSolution(solution.refusal() + " (--allow-uncertified ships it anyway)")
        warn_uncertified(solution)
    return solution


def solved_spec(args, generation: bool = False):
    """(spec, solution) of args.spec (see certified_solution).

    The spec (and with `generation` its [timing], [jets], [output]) is checked
    before the slow solve, so a bad one is reported at once.
    """
    from .model.spec import load

    spec = load(args.spec)
    if generation:
        spec.require_generation()
    solution = certified_solution(args)
    if solution.spec_sha256 != spec.sha256:
        raise SpecError(args.spec, "the file changed while it was being solved; run again")
    return spec, solution


def _emit(output, text: str, files: dict | None = None) -> None:
    """The command's result: into the file -o named (checked before the work), or to standard output.

    `files` (path -> data) are written with it, all or none: they are staged
    first and published only once the result is out, so a full disk or a
    closed standard output leaves none of them.
    """
    files = dict(files or {})
    if output is not None:
        files[output] = text
    with outputs.Staged(files) as staged:
        if output is None:
            sys.stdout.write(text)
            sys.stdout.flush()
        with outputs.locked(staged.folders):
            staged.publish()


class SolveCommand:
    name = "solve"

    @staticmethod
    def add_parser(sub):
        s = sub.add_parser("solve", help="solve a spec and print the switch table")
        s.add_argument("spec", help="spec file (TOML), see docs/spec.md")
        s.add_argument("--json", action="store_true", help="print JSON (schema jetshape.solution/2.1)")
        s.add_argument("-o", "--output", help="write to this file instead of standard output")
        add_solve_options(s)

    @staticmethod
    def run(args) -> int:
        if args.output is not None:
            outputs.check_file(args.output, [args.spec])
        solution = certified_solution(args)
        text = solution.to_json() if args.json else solution.summary()
        _emit(args.output, text)
        return 0


def report_envelope(verification) -> None:
    """One line on stderr: what the envelope check covered, and where it shrank the envelope."""
    v = verification.as_dict()
    print(f"jetshape: envelope verified at {v['points_checked']} points (grid "
          f"{v['grid_points_per_axis']} per axis and random ones): on-board times within "
          f"{v['max_time_error_s']:.2g} s of the certified optimum, at most {v['max_iterations']} Newton iterations "
          f"(mean {v['mean_iterations']:.2f}) from a start table of {v['start_cells_per_axis']} "
          f"cell{'s' if v['start_cells_per_axis'] != 1 else ''} per axis"
          + (f", {v['start_leaves']} leaves at most {v['tree_depth']} splits deep" if v["tree_depth"] else "")
          + f", {v['flash']['starts']} start{'s' if v['flash']['starts'] != 1 else ''}; re-solver data {v['flash']['total_bytes']} bytes"
          + (f" of the {v['max_table_bytes']}-byte budget" if v["max_table_bytes"] else ""), file=sys.stderr)
    if verification.shrunk:
        print(f"jetshape: ENVELOPE SHRUNK (--shrink-envelope): {verification.declared_failures} points of the declared "
              f"envelope failed; generated for {verification.verified.text()} instead of the declared "
              f"{verification.declared.text()}", file=sys.stderr)


def _verification_cache(args):
    """The vcache.Cache of --cache-dir (or its default), None with --no-cache; UsageError if it is not a folder."""
    from .onboard import vcache

    if args.no_cache:
        return None
    folder = Path(args.cache_dir) if args.cache_dir is not None else vcache.default_dir()
    option = "--cache-dir" if args.cache_dir is not None else f"the cache folder (${vcache.ENV_VAR} or the default)"
    if folder.exists() and not folder.is_dir():
        raise UsageError(option, f"{folder} is not a folder; give a folder, or --no-cache")
    return vcache.Cache(folder)


class GenerateCommand:
    name = "generate"

    @staticmethod
    def add_parser(sub):
        s = sub.add_parser("generate", help="quantize a spec's solution and write C sources and manifest.json")
        s.add_argument("spec", help="spec file (TOML) with [timing], [jets] and [output], see docs/spec.md")
        s.add_argument("-o", "--output", required=True,
                       help="folder to write into (created if missing); files an earlier run wrote there and this one does not are removed")
        s.add_argument("--shrink-envelope", action="store_true",
                       help="with [onboard]: where the envelope check fails, generate for the largest verified box"
                            " instead of failing (exit 3), and say so")
        s.add_argument("--require-authentication", action="store_true",
                       help="<PREFIX>_TABLE_LIMITS accept only authenticated (v2) images, as output.require_authentication = true")
        s.add_argument("--cache-dir", metavar="DIR",
                       help="with [onboard]: keep envelope checks here and skip one made before (default "
                            "$JETSHAPE_CACHE_DIR, else $XDG_CACHE_HOME/jetshape, else ~/.cache/jetshape)")
        s.add_argument("--no-cache", action="store_true", help="with [onboard]: check the envelope even if checked before")
        s.add_argument("--progress", action="store_true",
                       help="show the stage, points verified and start table size on standard error even when it is "
                            "not a terminal (on a terminal it is shown anyway)")
        add_solve_options(s)

    @staticmethod
    def run(args) -> int:
        from dataclasses import replace

        from .emit import codegen
        from .onboard import onboard
        from .schedule import quantize

        outputs.check_folder(args.output)
        cache = _verification_cache(args)
        with progress.shown(sys.stderr, args.progress or sys.stderr.isatty()):
            progress.stage("solve")
            spec, solution = solved_spec(args, generation=True)
            if args.require_authentication:
                spec = replace(spec, require_authentication=True)
            spec.require_generation()
            quantize.quantize(spec, solution)  # a schedule over a [timing] limit is refused before the envelope check
            resolver = onboard.build(spec, solution, shrink=args.shrink_envelope,
                                     bound=False if args.no_bound else None, cache=cache)
        if resolver is not None:
            report_envelope(resolver.verification)
            if cache is not None:
                print(f"jetshape: verification: {cache.outcome} (cache {cache.folder})", file=sys.stderr)
        files = codegen.generate(spec, solution, resolver)
        removed, kept = codegen.write_outputs(args.output, files, [args.spec])
        print(f"jetshape: wrote {', '.join(files)} to {args.output}", file=sys.stderr)
        if removed:
            print(f"jetshape: removed {', '.join(removed)}: written by an earlier run, not by this one", file=sys.stderr)
        for name in kept:
            print(f"jetshape: left {name}: an earlier run wrote it, but it was changed since", file=sys.stderr)
        return 0


class UplinkCommand:
    name = "uplink"

    @staticmethod
    def add_parser(sub):
        s = sub.add_parser("uplink", help="write the binary table image of a spec for uplink (docs/table-format.md), "
                                          "also as a cFE table file and/or CCSDS packets (docs/uplink.md)")
        s.add_argument("spec", help="spec file (TOML) with [timing], [jets] and [output]")
        s.add_argument("-o", "--output", required=True, help="file to write (e.g. table.bin; switch.tbl with --format cfe-tbl)")
        s.add_argument("--spacecraft-id", type=_u32, required=True)
        s.add_argument("--table-id", type=_u32, required=True)
        s.add_argument("--version", type=_u32, required=True, help="monotonic table version (must exceed the active one)")
        s.add_argument("--thruster-config", type=_u32, required=True, help="id of the thruster configuration")
        s.add_argument("--limits-out", help="also write the on-board limits this spec implies (JSON)")
        s.add_argument("--key-file", help="authenticate the image (format v2, HMAC-SHA-256) with this key file "
                                          "(docs/table-format.md, \"Key files\"; `jetshape keygen` makes one); never kept in the image or the C")
        add_packaging_options(s)
        add_solve_options(s)

    @staticmethod
    def run(args) -> int:
        from .model.spec import load
        from .image.uplink import write_uplink

        packaging = _packaging(args)  # bad packaging options are refused before the solve
        outputs.check_file(args.output, [args.spec])
        if args.limits_out is not None:
            outputs.check_file(args.limits_out, [args.spec])
            if outputs.same_file(args.limits_out, args.output):
                raise OutputError(args.limits_out, "is also the image (-o); give another file")
        key = _key(args.key_file)  # a bad key file is refused before the solve
        if key is None and load(args.spec).require_authentication:
            raise SpecError("--key-file", f"is required: {args.spec} sets output.require_authentication = true "
                                          "(the spacecraft takes only authenticated images)")
        solved = solved_spec(args, generation=True)
        try:
            schedule = write_uplink(*solved, args.output, spacecraft_id=args.spacecraft_id,
                                    table_id=args.table_id, version=args.version,
                                    thruster_config_id=args.thruster_config, limits_out=args.limits_out, key=key,
                                    packaging=packaging)
        except table.TableImageError as e:
            print(f"jetshape uplink: the image would be rejected on board: {e}", file=sys.stderr)
            return EXIT_CHECK
        kind = ("a cFE table file" if args.format == "cfe-tbl" else "an image") + (
            f" in CCSDS packets of APID {args.ccsds}" if args.ccsds is not None else "")
        print(f"jetshape: wrote {args.output}: {kind} ({len(schedule.ticks)} edges, version {args.version})",
              file=sys.stderr)
        return 0


def _ranged(low: int, high: int):
    def parse(text: str) -> int:
        try:
            value = int(text, 0)
        except ValueError:
            value = None
        if value is None or not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be an integer {low} .. {high} (got {text})")
        return value
    return parse


def _checked_text(problem):
    def parse(text: str) -> str:
        message = problem(text)
        if message:
            raise argparse.ArgumentTypeError(message)
        return text
    return parse


def add_packaging_options(s) -> None:
    """uplink's cFE table file and CCSDS packet options (docs/uplink.md)."""
    from .image import ccsds, cfe

    s.add_argument("--format", choices=["image", "cfe-tbl"], default="image",
                   help="image: the jetshape table image (default); cfe-tbl: that image as the data of a cFE table "
                        "file (cFE FS header and table header, spacecraft id from --spacecraft-id)")
    s.add_argument("--cfe-table-name", type=_checked_text(cfe.table_name_problem), metavar="APP.TABLE",
                   help=f"with --format cfe-tbl (required): the table's registered name, application name 1.."
                        f"{cfe.APP_NAME_MAX} and table name 1..{cfe.TABLE_NAME_MAX} characters")
    s.add_argument("--cfe-processor-id", type=_u32, metavar="N", help=f"with --format cfe-tbl: the FS header's processor id, {U32} (default 0)")
    s.add_argument("--cfe-application-id", type=_u32, metavar="N", help=f"with --format cfe-tbl: the FS header's application id, {U32} (default 0)")
    s.add_argument("--cfe-description", type=_checked_text(cfe.description_problem), metavar="TEXT",
                   help=f"with --format cfe-tbl: the FS header's description, printable ASCII, at most "
                        f"{cfe.DESCRIPTION_LEN - 1} characters (default \"jetshape jet table\")")
    s.add_argument("--ccsds", type=_ranged(0, ccsds.MAX_APID), metavar="APID",
                   help=f"write the file as CCSDS telecommand Space Packets of this APID (0 .. {ccsds.MAX_APID}; "
                        f"needs jetshape[ccsds])")
    s.add_argument("--ccsds-max-data", type=_ranged(1, ccsds.MAX_DATA_LEN), metavar="BYTES",
                   help=f"with --ccsds: bytes of the file per packet, 1 .. {ccsds.MAX_DATA_LEN} "
                        f"(default {ccsds.DEFAULT_DATA_LEN})")
    s.add_argument("--ccsds-first-count", type=_ranged(0, ccsds.SEQ_MODULO - 1), metavar="N",
                   help=f"with --ccsds: the first packet's sequence count, 0 .. {ccsds.SEQ_MODULO - 1} (default 0)")


def _packaging(args):
    """The uplink.Packaging the options ask for; an option that does not go with the others is exit 2."""
    from .image import ccsds
    from .image.uplink import CfeFile, Packaging, Packets

    cfe_options = {"--cfe-table-name": args.cfe_table_name, "--cfe-processor-id": args.cfe_processor_id,
                   "--cfe-application-id": args.cfe_application_id, "--cfe-description": args.cfe_description}
    ccsds_options = {"--ccsds-max-data": args.ccsds_max_data, "--ccsds-first-count": args.ccsds_first_count}
    for option, value in cfe_options.items():
        if value is not None and args.format != "cfe-tbl":
            raise SpecError(option, "goes with --format cfe-tbl")
    for option, value in ccsds_options.items():
        if value is not None and args.ccsds is None:
            raise SpecError(option, "goes with --ccsds APID")
    cfe_file = packets = None
    if args.format == "cfe-tbl":
        if args.cfe_table_name is None:
            raise SpecError("--cfe-table-name", "is required with --format cfe-tbl (the table's registered "
                                                "name, APP.TABLE)")
        given = {k: v for k, v in (("processor_id", args.cfe_processor_id), ("application_id", args.cfe_application_id),
                                   ("description", args.cfe_description)) if v is not None}
        cfe_file = CfeFile(args.cfe_table_name, **given)
    if args.ccsds is not None:
        if not ccsds.available():
            raise SpecError("--ccsds", "needs the spacepackets library, which is not installed: "
                                       "pip install 'jetshape[ccsds]'")
        given = {k: v for k, v in (("max_data", args.ccsds_max_data), ("first_count", args.ccsds_first_count))
                 if v is not None}
        packets = Packets(args.ccsds, **given)
    return Packaging(cfe_file, packets)


def _key(path):
    """The table key of --key-file, or None; a key file jetshape cannot use is exit 2 naming the entry."""
    if path is None:
        return None
    try:
        return table.load_key(path)
    except table.KeyFileError as e:
        raise SpecError(f"{path}: {e.field}", e.message) from None


def _open_jets(mask: int, names: dict[int, str] | None = None) -> str:
    """The jets a mask opens: bit numbers, or "name (bit)" with names (a bit the names lack stays a number)."""
    names = names or {}
    return ",".join(f"{names[j]} ({j})" if j in names else str(j) for j in range(32) if mask >> j & 1) or "-"


def _inspect_text(path: str, size: int, found: table.Inspection, out, layers=(), names=None) -> None:
    print(f"{path}: {size} bytes", file=out)
    for layer in layers:
        print(f"  in                 {layer.summary()}", file=out)
    image = found.image
    if image is not None:
        print(f"  format             {image.format_major}.{image.format_minor}", file=out)
        print(f"  spacecraft id      {image.spacecraft_id}", file=out)
        print(f"  table id           {image.table_id}", file=out)
        print(f"  version            {image.version}", file=out)
        print(f"  thruster config    {image.thruster_config_id}", file=out)
        print(f"  tick rate          {image.tick_rate_hz} Hz", file=out)
        print(f"  duration           {image.duration_ticks} ticks ({image.duration_s:.6g} s)", file=out)
        print(f"  edges              {len(image.edges)}", file=out)
        print(f"  crc32              {found.crc_trailer:#010x}", file=out)
        print("      #        tick        mask  open jets", file=out)
        for i, (t, m) in enumerate(image.edges):
            print(f"  {i:5d}  {t:10d}  {m:#010x}  {_open_jets(m, names)}", file=out)
    elif found.edge_count is not None:
        print(f"  not decoded        {found.edge_count} edges, more than any table store holds ({table.CAP_MAX_EDGES})", file=out)
    if found.all_rules:
        checked = "all on-board rules"
    elif found.key_used:
        checked = "format rules 1-8 and authentication 9a-9c (no --limits)"
    else:
        checked = "format rules 1-8 only (no --limits)"
    print(f"  checked            {checked}", file=out)
    print(f"  status             {found.status}: {found.reason}", file=out)


def _inspect_json(path: str, size: int, found: table.Inspection, layers=(), names=None) -> dict:
    return {
        "schema": "jetshape.inspect/1",
        "file": path,
        "bytes": size,
        "valid": found.status == "OK",
        "status": found.status,
        "reason": found.reason,
        "checked": "all" if found.all_rules else ("format+auth" if found.key_used else "format"),
        "crc32": f"{found.crc_trailer:#010x}" if found.crc_trailer is not None else None,
        "table": found.image.summary_dict() if found.image is not None else None,
        "layers": [layer.summary_dict() for layer in layers],
    } | ({} if names is None else {"jet_names": {str(bit): name for bit, name in sorted(names.items())}})


class InspectCommand:
    """Decode an image and apply the on-board rules: all of them with --limits,
    the format rules 1-8 without. Exit 0 valid, 3 not (status and reason are
    printed), 2 on usage errors (bad options, unreadable file or limits)."""

    name = "inspect"

    @staticmethod
    def add_parser(sub):
        from .image import cfe

        s = sub.add_parser("inspect", help="decode a table image and apply the on-board rules (exit 0 valid, 3 not)",
                           description="Decode and check a jetshape table image, also inside a cFE table file "
                                       "and/or CCSDS packets (told apart by their first bytes, docs/uplink.md).")
        s.add_argument("image", help="table image file (.bin), cFE table file (.tbl) or CCSDS packet stream")
        s.add_argument("--limits", help="on-board limits (JSON or TOML); without it only the format rules 1-8 are checked")
        s.add_argument("--active-version", type=_u32, default=0,
                       help=f"version floor, {U32}: the image must be newer (default 0)")
        s.add_argument("--key-file", help="the spacecraft's key (docs/table-format.md, \"Key files\"; `jetshape keygen` makes one): the image must be "
                                          "authenticated (v2) with it, with or without --limits (a v1 image is E_UNAUTHENTICATED)")
        s.add_argument("--cfe-table-name", type=_checked_text(cfe.table_name_problem), metavar="APP.TABLE",
                       help="the name the table is registered under on board: the file must be a cFE table file "
                            "for that table")
        s.add_argument("--jets", metavar="FILE", help="name the jets: a manifest.json of `jetshape generate`, or the "
                                                     "spec (TOML) with the [jets] of this table")
        s.add_argument("--json", action="store_true", help="print JSON")

    @staticmethod
    def run(args) -> int:
        from .image import jet_names

        key = _key(args.key_file)
        names = None
        if args.jets is not None:
            try:
                names = jet_names.load(args.jets)
            except jet_names.JetNamesError as e:
                print(f"jetshape inspect: --jets {args.jets}: {e}", file=sys.stderr)
                return EXIT_SPEC
        try:
            data = inputs.read(args.image, table.MAX_IMAGE_BYTES).data
        except inputs.InputError as e:
            print(f"jetshape inspect: {args.image} {e}", file=sys.stderr)
            return EXIT_SPEC
        limits = None
        if args.limits:
            try:
                limits = table.load_limits(args.limits)
            except (ValueError, TypeError) as e:
                print(f"jetshape inspect: bad limits file {args.limits}: {e}", file=sys.stderr)
                return EXIT_SPEC
        from .image import ccsds, unwrap

        if ccsds.is_stream(data) and not ccsds.available():
            print(f"jetshape inspect: {args.image} starts as CCSDS packets; reading them needs the spacepackets "
                  f"library, which is not installed: pip install 'jetshape[ccsds]'", file=sys.stderr)
            return EXIT_SPEC
        layers, found = unwrap.inspect(data, limits, args.active_version, key, args.cfe_table_name)
        if args.json:
            print(json.dumps(_inspect_json(str(args.image), len(data), found, layers, names), indent=2))
        else:
            _inspect_text(args.image, len(data), found, sys.stdout, layers, names)
        return 0 if found.status == "OK" else EXIT_CHECK


class KeygenCommand:
    """A new table key file (random secret, mode 0600) for authenticated images."""

    name = "keygen"

    @staticmethod
    def add_parser(sub):
        s = sub.add_parser("keygen", help="write a new key file for authenticated table images (docs/table-format.md)",
                           description="Write a new key file: a random 32-byte secret from the operating system, "
                                       "readable by its owner only. Keep it out of version control.")
        s.add_argument("--key-id", type=_u32, required=True, help=f"the key's id, {U32}: it goes into every image's header")
        s.add_argument("-o", "--output", required=True, help="key file to write (refused if it exists)")

    @staticmethod
    def run(args) -> int:
        outputs.check_file(args.output, [])
        try:
            table.write_key(args.output, table.generate_key(args.key_id))
        except FileExistsError:
            raise OutputError(args.output, "exists: a key file is never overwritten (remove it first)") from None
        except OSError as e:
            raise OutputError(args.output, e.strerror or str(e)) from None
        print(f"jetshape: wrote key {args.key_id} to {args.output} (mode 0600)", file=sys.stderr)
        return 0


class ReportCommand:
    name = "report"

    @staticmethod
    def add_parser(sub):
        s = sub.add_parser("report", help="write the figures and comparison table of a spec (HTML + PNG)")
        s.add_argument("spec", help="spec file (TOML), see docs/spec.md")
        s.add_argument("-o", "--output", required=True,
                       help="report folder, replaced as a whole: new, empty, or an earlier report (it holds .jetshape-report)")
        add_solve_options(s)

    @staticmethod
    def run(args) -> int:
        if importlib.util.find_spec("matplotlib") is None:
            print("jetshape report: needs matplotlib, which is not installed: pip install 'jetshape[report]'",
                  file=sys.stderr)
            return EXIT_SPEC
        from .report.report import MARKER, write_report

        outputs.check_folder(args.output, [args.spec], marker=MARKER)
        spec, solution = solved_spec(args)  # nothing written yet
        index = write_report(spec, Path(args.output), solution, [args.spec])
        print(f"report written: {index}")
        return 0


MAX_SAMPLES = 10**9


def _samples(text: str) -> int:
    """A sample count: an integer, or an integer-valued float literal such as 1e5."""
    try:
        value = int(text)
    except ValueError:
        try:
            number = float(text)
        except ValueError:
            number = 0.0
        value = int(number) if number.is_integer() else 0
    if not 1 <= value <= MAX_SAMPLES:
        raise argparse.ArgumentTypeError(f"must be an integer 1 .. {MAX_SAMPLES} (got {text})")
    return value


def _workers(text: str) -> int:
    value = int(text) if text.isdigit() else 0
    if not 1 <= value <= 1024:
        raise argparse.ArgumentTypeError(f"must be an integer 1 .. 1024 (got {text})")
    return value


def add_cluster_options(s) -> None:
    """The options of every command that runs on a cluster."""
    s.add_argument("--scheduler", help="address of a running dask scheduler (tcp://HOST:PORT) whose workers have this "
                                       "jetshape installed; 'in-process' runs everything in this process; default: a "
                                       "local cluster of one worker process per core")
    s.add_argument("--workers", type=_workers, help="worker processes of the local cluster (default: one per core)")
    s.add_argument("--no-progress", action="store_true", help="no progress bar on standard error")


def _progress(args, total: int, unit: str):
    from tqdm import tqdm

    return tqdm(total=total, unit=unit, unit_scale=True, file=sys.stderr, disable=args.no_progress, smoothing=0.1)


def add_output_and_plot(s, schema: str, figure: str) -> None:
    """--json, -o and --plot of a command that prints a result and can draw it."""
    s.add_argument("--json", action="store_true", help=f"print JSON (schema {schema})")
    s.add_argument("-o", "--output", help="write to this file instead of standard output")
    s.add_argument("--plot", help=f"also write {figure} to this PNG file")


def check_output_and_plot(args) -> None:
    """-o and --plot: each a file jetshape may replace, and not the same one."""
    for path in (args.output, args.plot):
        if path is not None:
            outputs.check_file(path, [args.spec])
    if args.output is not None and args.plot is not None and outputs.same_file(args.output, args.plot):
        raise OutputError(args.plot, "is also the result file (-o); give another file")


class MontecarloCommand:
    name = "montecarlo"

    @staticmethod
    def add_parser(sub):
        s = sub.add_parser("montecarlo", help="dispersions of the quantized schedule: percentiles of residual vibration, "
                                              "position and velocity error (docs/montecarlo.md)")
        s.add_argument("spec", help="spec file (TOML) with [timing], [jets], [output] and optionally [dispersion]")
        s.add_argument("--samples", type=_samples, required=True, help="number of dispersed samples")
        add_output_and_plot(s, "jetshape.montecarlo/1", "the histogram and sensitivity figure")
        add_cluster_options(s)
        add_solve_options(s)

    @staticmethod
    def run(args) -> int:
        from .campaigns import montecarlo
        from .campaigns.cluster import Engine
        from .schedule.quantize import quantize
        from .model.spec import load

        if args.plot is not None and importlib.util.find_spec("matplotlib") is None:
            print("jetshape montecarlo: --plot needs matplotlib, which is not installed: pip install 'jetshape[report]'",
                  file=sys.stderr)
            return EXIT_SPEC
        check_output_and_plot(args)
        load(args.spec).require_generation()  # a bad spec is refused before a cluster starts
        with Engine(args.scheduler, args.workers) as engine:  # and a bad --scheduler before the solve
            spec, solution = solved_spec(args, generation=True)
            schedule = quantize(spec, solution)
            campaign = montecarlo.campaign(spec, schedule, solution.tf)
            with _progress(args, args.samples, "sample") as bar:
                bar.set_description(engine.describe())
                result = montecarlo.run(campaign, args.samples, engine, progress=bar.update).as_dict(spec, schedule)
        text = json.dumps(result, indent=2) + "\n" if args.json else montecarlo.summary(result)
        _emit(args.output, text, {args.plot: montecarlo.figure_png(result)} if args.plot is not None else None)
        return 0


class SweepCommand:
    """Solve a grid of specs; exit 0 when every point is certified, 4 when some is not (all are listed)."""

    name = "sweep"

    @staticmethod
    def add_parser(sub):
        s = sub.add_parser("sweep", help="a family of certified solutions over a grid of spec values (docs/sweep.md)")
        s.add_argument("spec", help="spec file (TOML), see docs/spec.md")
        s.add_argument("--vary", action="append", required=True, metavar="KEY=START:STOP:COUNT",
                       help="an axis of the grid: COUNT values from START to STOP of the spec key section.key; a "
                            "list-valued key (maneuver.final_position) is scaled by the value. Repeat for more axes")
        s.add_argument("-o", "--output", required=True,
                       help="folder replaced as a whole: new, empty, or an earlier sweep (it holds .jetshape-sweep)")
        add_cluster_options(s)
        add_solve_options(s)

    @staticmethod
    def run(args) -> int:
        from .campaigns import sweep
        from .campaigns.cluster import Engine
        from .model.spec import parse, read

        axes = [sweep.parse_vary(text) for text in args.vary]
        keys = [a.key for a in axes]
        if len(set(keys)) != len(keys):
            raise UsageError("--vary", "names a key twice: one axis per key")
        outputs.check_folder(args.output, [args.spec], marker=sweep.MARKER, what="sweep")
        doc = read(args.spec)
        base = parse(doc, args.spec)  # a bad spec is refused before anything runs
        points = sweep.grid(axes)
        bound = False if args.no_bound else None
        tasks = [(sweep.point_document(doc, axes, v), args.spec, bound, args.allow_uncertified) for v in points]
        with Engine(args.scheduler, args.workers) as engine, _progress(args, len(points), "point") as bar:
            bar.set_description(engine.describe())
            results = sweep.run(engine, tasks, bar.update)
        texts = sweep.files(args.spec, doc, base.sha256, axes, points, results)
        names = sweep.labels(doc, axes)
        figure = importlib.util.find_spec("matplotlib") is not None
        note = "jetshape sweep: this folder is replaced as a whole by the next `jetshape sweep`\n"
        with outputs.replaced_folder(args.output, sweep.MARKER, note) as tmp:
            for name, text in texts.items():
                (tmp / name).write_text(text, encoding="utf-8")
            if figure:
                sweep.tf_figure(names, axes, points, results, tmp / "tf.png")
        for i, (values, result) in enumerate(zip(points, results)):
            print(sweep.point_line(i, names, values, result))
        failed = json.loads(texts["index.json"])["failed"]
        print(f"jetshape: wrote {len(points) - len(failed)} solutions of {len(points)} points, index.json"
              f"{', tf.png' if figure else ' (no tf.png: needs matplotlib)'} to {args.output}", file=sys.stderr)
        if failed:
            shown = ", ".join(map(str, failed[:20])) + (", ..." if len(failed) > 20 else "")
            print(f"jetshape: {len(failed)} points not solved or not certified (index.json says why): {shown}",
                  file=sys.stderr)
            return EXIT_NO_SOLUTION
        return 0


def _frequency_scale(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0.1 <= value <= 10:
        raise argparse.ArgumentTypeError(f"must be a number 0.1 .. 10 (got {text})")
    return value


class FlyCommand:
    """The quantized table flown in Basilisk against the exact response (docs/fly.md)."""

    name = "fly"

    @staticmethod
    def add_parser(sub):
        s = sub.add_parser("fly", help="fly the quantized table in Basilisk and compare with the exact response "
                                       "(docs/fly.md; needs jetshape[basilisk])")
        s.add_argument("spec", help="spec file (TOML) with [timing], [jets], [output]")
        s.add_argument("--frequency-scale", type=_frequency_scale, default=1.0, metavar="S",
                       help="fly a mistuned plant: every flexible frequency times S (0.1 .. 10, default 1)")
        add_output_and_plot(s, "jetshape.fly/1", "the flight against the exact response")
        add_solve_options(s)

    @staticmethod
    def run(args) -> int:
        for module, extra in (("Basilisk", "basilisk"), ("matplotlib", "report")):
            if (module == "Basilisk" or args.plot is not None) and importlib.util.find_spec(module) is None:
                print(f"jetshape fly: needs {module}, which is not installed: pip install 'jetshape[{extra}]'",
                      file=sys.stderr)
                return EXIT_SPEC
        from .campaigns import fly
        from .schedule.quantize import quantize

        check_output_and_plot(args)
        spec, solution = solved_spec(args, generation=True)
        schedule = quantize(spec, solution)
        flight = fly.fly(spec, schedule, args.frequency_scale)
        result = fly.as_dict(spec, schedule, flight, solution.tf)
        if args.plot is not None:
            fly.plot(flight, args.plot)
        _emit(args.output, json.dumps(result, indent=2) + "\n" if args.json else fly.summary(result))
        return 0


COMMANDS = [SolveCommand, GenerateCommand, UplinkCommand, InspectCommand, KeygenCommand, ReportCommand,
            MontecarloCommand, SweepCommand, FlyCommand]


class _PrintAndExit(argparse.Action):
    """--version, --cmake-dir and --constraints: print one line, exit 0, no command needed."""

    def __init__(self, option_strings, dest, text, **kwargs):
        super().__init__(option_strings, dest, nargs=0, **kwargs)
        self.text = text

    def __call__(self, parser, namespace, values, option_string=None):
        print(self.text())
        parser.exit(0)


def _version() -> str:
    from .util.versions import jetshape_version

    return f"jetshape {jetshape_version()}"


def _cmake_dir() -> str:
    from .util.resources import cmake_dir

    return str(cmake_dir())


def _constraints() -> str:
    from .util.resources import constraints_file

    return str(constraints_file())


def _quiet_stdout(stream) -> None:
    """Point standard output at /dev/null, so the interpreter's final flush cannot fail again."""
    try:
        fd = stream.fileno()
    except (AttributeError, OSError, ValueError):
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


class StdoutError(Exception):
    """Standard output cannot be written (a full disk, a closed descriptor): the result did not get out."""


class _Stdout:
    """Standard output for one run: a write that fails (but for EPIPE) is a StdoutError, a closed one too.

    A path that is not valid in the locale's encoding (a folder named with
    byte 0xff under UTF-8) is printed as the bytes it was given, as
    standard error does, instead of failing the run after its work.
    """

    def __init__(self, stream):
        self._stream = stream
        self._errors = getattr(stream, "errors", None)
        if self._errors is not None and hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="surrogateescape")

    def restore(self):
        if self._errors is not None and hasattr(self._stream, "reconfigure"):
            try:
                self._stream.reconfigure(errors=self._errors)
            except (OSError, ValueError):  # it flushes: what is left of a failed run's output goes nowhere
                pass

    def _call(self, name, *args):
        if self._stream is None:
            raise StdoutError("it is closed")
        try:
            return getattr(self._stream, name)(*args)
        except BrokenPipeError:
            raise
        except (OSError, ValueError) as e:  # ValueError: a stream closed meanwhile
            raise StdoutError(getattr(e, "strerror", None) or str(e)) from None

    def write(self, text):
        return self._call("write", text)

    def flush(self):
        return self._call("flush")

    def __getattr__(self, name):
        return getattr(self._stream, name)


SIGNAL_EXITS = {KeyboardInterrupt: ("SIGINT", 128 + signal.SIGINT), Terminated: ("SIGTERM", 128 + signal.SIGTERM)}


@contextlib.contextmanager
def _warnings_as_lines():
    """A SpecDeprecation (a spec key under its old name) as one line on stderr, not Python's two with a
    source line; shown once a run, however often the spec is read."""
    with warnings.catch_warnings():
        warnings.simplefilter("default", SpecDeprecation)
        shown = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None):
            if issubclass(category, SpecDeprecation):
                print(f"jetshape: warning: {message}", file=sys.stderr)
            else:
                shown(message, category, filename, lineno, file, line)

        warnings.showwarning = show
        yield


def main(argv=None) -> int:
    """Run one command: its exit status; one line on stderr for every way it can fail (the module docstring)."""
    blas.single_threaded()
    stdout = sys.stdout
    sys.stdout = wrapped = _Stdout(stdout)
    try:
        with signals.handled(), _warnings_as_lines():
            status = _main(argv)
        sys.stdout.flush()
        return status
    except BrokenPipeError:
        # The reader of standard output went away (`jetshape inspect --json | head`):
        # stop quietly, as a tool killed by SIGPIPE would.
        _quiet_stdout(stdout)
        return EXIT_PIPE
    except StdoutError as e:
        print(f"jetshape: cannot write standard output: {e}", file=sys.stderr)
        _quiet_stdout(stdout)
        return EXIT_SPEC
    except (KeyboardInterrupt, Terminated) as e:
        name, status = SIGNAL_EXITS[type(e)]
        print(f"jetshape: stopped by {name}; nothing half written", file=sys.stderr)
        return status
    finally:
        wrapped.restore()
        sys.stdout = stdout


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command (docs/design.md's command table is checked against it)."""
    parser = _Parser(prog="jetshape", description="Robust time-optimal thruster switch tables for flexible spacecraft.")
    parser.add_argument("--version", action=_PrintAndExit, text=_version, help="print the version and exit")
    parser.add_argument("--cmake-dir", action=_PrintAndExit, text=_cmake_dir,
                        help="print the folder of jetshapeConfig.cmake (for find_package(jetshape)) and exit")
    parser.add_argument("--constraints", action=_PrintAndExit, text=_constraints,
                        help="print the path of the exact versions jetshape was tested with, bsk included "
                             "(for pip install -c) and exit")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def _main(argv) -> int:
    args = build_parser().parse_args(argv)
    run = {c.name: c.run for c in COMMANDS}[args.command]
    try:
        return run(args)
    except UsageError as e:
        print(f"jetshape: usage error: {e}", file=sys.stderr)
        return EXIT_SPEC
    except SpecError as e:
        print(f"jetshape: spec error: {e}", file=sys.stderr)
        return EXIT_SPEC
    except OutputError as e:
        print(f"jetshape: cannot write {e}", file=sys.stderr)
        return EXIT_SPEC
    except ClusterError as e:
        print(f"jetshape: --scheduler: cannot use the dask scheduler {e}", file=sys.stderr)
        return EXIT_SPEC
    except QualityError as e:
        print(f"jetshape: quantized schedule rejected, nothing written: {e}", file=sys.stderr)
        return EXIT_CHECK
    except EnvelopeError as e:
        print(f"jetshape: on-board envelope not verified, nothing written: {e}", file=sys.stderr)
        return EXIT_CHECK
    except NoSolution as e:
        spec = getattr(args, "spec", None)
        print(f"jetshape: no solution{f' for {spec}' if spec else ''}: {e}", file=sys.stderr)
        return EXIT_NO_SOLUTION


if __name__ == "__main__":
    sys.exit(main())
