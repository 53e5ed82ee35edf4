"""Ground side of the table image: `jetshape uplink` and `jetshape inspect`.

`uplink` solves and quantizes a spec exactly as `generate` does, derives the
on-board limits the spec implies (jets, their opposing pairs, minimum on/off
ticks, tick rate), and writes the image only if it passes those limits under
the same rules the spacecraft applies (table.validate). `inspect` is
table.inspect_main.
"""
from __future__ import annotations

import argparse
import json
import sys

from . import table
from .atomic import write_atomic
from .quantize import limit_ticks, quantize

U32 = "a u32 (0 .. 4294967295)"


def _u32(text: str) -> int:
    value = int(text, 0)
    if not 0 <= value <= table.U32_MAX:
        raise argparse.ArgumentTypeError(f"must be {U32} (got {text})")
    return value


def limits_for(spec, schedule, spacecraft_id: int, table_id: int, thruster_config_id: int) -> table.OnboardLimits:
    """The on-board limits this spec's jets and timing imply."""
    jets = spec.jets
    pos, neg = jets.side_mask(1), jets.side_mask(-1)
    if spec.actuator == "two-sided":
        allowed = (pos, neg)
        pairs = tuple(sorted((min(a.bit, b.bit), max(a.bit, b.bit)) for a in jets.jets for b in jets.jets if a.side == 1 and b.side == -1))
    else:  # the robust one-sided schedules fire both jets at once (paper Eq. 59)
        allowed = (pos, neg, pos | neg)
        pairs = ()
    rate = spec.timing.tick_rate
    return table.OnboardLimits(
        spacecraft_id=spacecraft_id,
        table_id=table_id,
        thruster_config_id=thruster_config_id,
        tick_rate_hz=rate,
        max_edges=table.CAP_MAX_EDGES,
        jet_count=max(j.bit for j in jets.jets) + 1,
        allowed_masks=allowed,
        forbidden_pairs=pairs,
        min_on_ticks=limit_ticks(spec.timing.min_on_time, rate),
        min_off_ticks=limit_ticks(spec.timing.min_off_time, rate),
    )


class UplinkCommand:
    name = "uplink"

    @staticmethod
    def add_parser(sub):
        s = sub.add_parser("uplink", help="write the binary table image of a spec for uplink (docs/table-format.md)")
        s.add_argument("spec", help="spec file (TOML) with [timing], [jets] and [output]")
        s.add_argument("-o", "--output", required=True, help="image file to write (e.g. table.bin)")
        s.add_argument("--spacecraft-id", type=_u32, required=True)
        s.add_argument("--table-id", type=_u32, required=True)
        s.add_argument("--version", type=_u32, required=True, help="monotonic table version (must exceed the active one)")
        s.add_argument("--thruster-config", type=_u32, required=True, help="id of the thruster configuration")
        s.add_argument("--limits-out", help="also write the on-board limits this spec implies (JSON)")
        s.add_argument("--require-certificate", action="store_true", help="exit 3 unless certified time-optimal")

    @staticmethod
    def run(args) -> int:
        from .cli import EXIT_CHECK, certified_solution
        from .spec import load

        load(args.spec).require_generation()  # fail fast, before the solve
        solution = certified_solution(args)
        if solution is None:
            return EXIT_CHECK
        spec = load(args.spec)
        schedule = quantize(spec, solution)
        limits = limits_for(spec, schedule, args.spacecraft_id, args.table_id, args.thruster_config)
        try:
            table.write_image(
                args.output,
                zip(schedule.ticks, schedule.masks),
                spacecraft_id=args.spacecraft_id,
                table_id=args.table_id,
                version=args.version,
                thruster_config_id=args.thruster_config,
                tick_rate_hz=schedule.tick_rate,
                limits=limits,
            )
        except table.TableImageError as e:
            print(f"jetshape uplink: the image would be rejected on board: {e}", file=sys.stderr)
            return EXIT_CHECK
        if args.limits_out:
            write_atomic(args.limits_out, json.dumps(limits.to_dict(), indent=2, sort_keys=True) + "\n")
        print(f"jetshape: wrote {args.output} ({len(schedule.ticks)} edges, version {args.version})", file=sys.stderr)
        return 0


class InspectCommand:
    name = "inspect"

    @staticmethod
    def add_parser(sub):
        s = sub.add_parser("inspect", help="decode a table image and apply the on-board rules (exit 0 valid, 3 not)", add_help=False)
        s.add_argument("args", nargs=argparse.REMAINDER, help="IMAGE [--limits FILE] [--active-version N] [--json]")

    @staticmethod
    def run(args) -> int:
        return table.inspect_main(args.args)
