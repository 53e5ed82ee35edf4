"""Ground side of the table image (`jetshape uplink`).

The spec's solution is quantized exactly as `generate` does; the on-board
limits the spec implies (jets, their opposing pairs, minimum on/off ticks,
tick rate) are derived, and the image is written only if it passes those
limits under the same rules the spacecraft applies (table.validate).
"""
from __future__ import annotations

import json

from . import outputs, table
from .quantize import Schedule, limit_ticks, quantize


def limits_for(spec, spacecraft_id: int, table_id: int, thruster_config_id: int,
               require_authentication: bool = False) -> table.OnboardLimits:
    """The on-board limits this spec's jets and timing imply.

    The one source of them: `uplink --limits-out` writes them as JSON and
    `generate` as the `<PREFIX>_TABLE_LIMITS(...)` initializer of the config
    header (codegen.limits_initializer). They require authentication when the
    spec's [output] says so or `require_authentication` is given (uplink
    with a key, generate --require-authentication).
    """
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
        require_authentication=spec.require_authentication or require_authentication,
    )


def write_uplink(spec, solution, path, *, spacecraft_id: int, table_id: int, version: int,
                 thruster_config_id: int, limits_out=None, key: table.TableKey | None = None) -> Schedule:
    """Write the image of the spec's quantized schedule to `path` (and its limits as JSON to `limits_out`).

    With `key` the image is authenticated (format v2) and the limits require
    authentication, so the spacecraft cannot be made to take a v1 image
    instead; without a key where the spec requires it, table.TableImageError
    (E_UNAUTHENTICATED). Both files are written
    or neither: table.TableImageError when the image
    would be rejected on board, QualityError when the quantized schedule
    breaks the spec's figure limits, OutputError when a file cannot be written.
    """
    schedule = quantize(spec, solution)
    limits = limits_for(spec, spacecraft_id, table_id, thruster_config_id, require_authentication=key is not None)
    files = {path: table.build_image(
        zip(schedule.ticks, schedule.masks),
        spacecraft_id=spacecraft_id,
        table_id=table_id,
        version=version,
        thruster_config_id=thruster_config_id,
        tick_rate_hz=schedule.tick_rate,
        limits=limits,
        key=key,
    )}
    if limits_out is not None:
        files[limits_out] = json.dumps(limits.to_dict(), indent=2, sort_keys=True) + "\n"
    outputs.write_files(files)
    return schedule
