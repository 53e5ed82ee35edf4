"""Ground side of the table image (`jetshape uplink`).

The spec's solution is quantized exactly as `generate` does; the on-board
limits the spec implies (jets, their opposing pairs, minimum on/off ticks,
tick rate) are derived, and the image is written only if it passes those
limits under the same rules the spacecraft applies (table.validate). It may
be written as the data of a cFE table file and/or cut into CCSDS packets
(`Packaging`).
"""
from __future__ import annotations

import json
from dataclasses import dataclass

from . import ccsds, cfe, table, unwrap
from ..util import outputs
from ..schedule.quantize import Schedule, quantize


def limits_for(spec, spacecraft_id: int, table_id: int, thruster_config_id: int,
               require_authentication: bool = False) -> table.OnboardLimits:
    """The on-board limits this spec's jets and timing imply.

    The one source of them: `uplink --limits-out` writes them as JSON and
    `generate` as the `<PREFIX>_TABLE_LIMITS(...)` initializer of the config
    header (templates/config.h.j2). They require authentication when the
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
    return table.OnboardLimits(
        spacecraft_id=spacecraft_id,
        table_id=table_id,
        thruster_config_id=thruster_config_id,
        tick_rate_hz=spec.timing.tick_rate,
        max_edges=table.CAP_MAX_EDGES,
        jet_count=max(j.bit for j in jets.jets) + 1,
        allowed_masks=allowed,
        forbidden_pairs=pairs,
        min_on_ticks=spec.timing.min_on_ticks,
        min_off_ticks=spec.timing.min_off_ticks,
        require_authentication=spec.require_authentication or require_authentication,
    )


@dataclass(frozen=True)
class CfeFile:
    """The cFE table file the image goes into: its table name "APP.TABLE" and header ids."""

    table_name: str
    processor_id: int = 0
    application_id: int = 0
    description: str = "jetshape jet table"


@dataclass(frozen=True)
class Packets:
    """The CCSDS telecommand packets the file is cut into."""

    apid: int
    max_data: int = ccsds.DEFAULT_DATA_LEN
    first_count: int = 0


@dataclass(frozen=True)
class Packaging:
    """What goes around the image: nothing, a cFE table file, CCSDS packets, or packets of a cFE file."""

    cfe_file: CfeFile | None = None
    packets: Packets | None = None

    def wrap(self, image: bytes, spacecraft_id: int) -> bytes:
        data = image
        if self.cfe_file is not None:
            f = self.cfe_file
            data = cfe.encode(cfe.TableFile(f.table_name, spacecraft_id, f.processor_id, f.application_id,
                                            f.description, data))
        if self.packets is not None:
            p = self.packets
            data = ccsds.segment(data, p.apid, max_data=p.max_data, first_count=p.first_count)
        if not unwrap.round_trips(data, image):  # self-check: what we write is what was meant
            raise RuntimeError("internal error: the uplink file does not take apart into its image")
        return data


def write_uplink(spec, solution, path, *, spacecraft_id: int, table_id: int, version: int,
                 thruster_config_id: int, limits_out=None, key: table.TableKey | None = None,
                 packaging: Packaging = Packaging()) -> Schedule:
    """Write the image of the spec's quantized schedule to `path` (and its limits as JSON to `limits_out`).

    With `key` the image is authenticated (format v2) and the limits require
    authentication, so the spacecraft cannot be made to take a v1 image
    instead; without a key where the spec requires it, table.TableImageError
    (E_UNAUTHENTICATED). `packaging` puts the image into a cFE table file
    and/or CCSDS packets. Both files are written
    or neither: table.TableImageError when the image
    would be rejected on board, QualityError when the quantized schedule
    breaks the spec's figure limits, OutputError when a file cannot be written.
    """
    schedule = quantize(spec, solution)
    limits = limits_for(spec, spacecraft_id, table_id, thruster_config_id, require_authentication=key is not None)
    image = table.build_image(
        zip(schedule.ticks, schedule.masks),
        spacecraft_id=spacecraft_id,
        table_id=table_id,
        version=version,
        thruster_config_id=thruster_config_id,
        tick_rate_hz=schedule.tick_rate,
        limits=limits,
        key=key,
    )
    files = {path: packaging.wrap(image, spacecraft_id)}
    if limits_out is not None:
        files[limits_out] = json.dumps(limits.to_dict(), indent=2, sort_keys=True) + "\n"
    outputs.write_files(files)
    return schedule
