"""CCSDS Space Packets (`uplink --ccsds APID`): a file cut into telecommand packets, and put back together.

The packets (CCSDS 133.0-B-2, built and parsed by the `spacepackets`
library, extra `jetshape[ccsds]`) carry no secondary header: the packet data
fields, in sequence-count order, are the file. A file that fits one packet
is sent unsegmented; a longer one as a first packet, continuations and a
last packet, with consecutive sequence counts (modulo 2^14).

`reassemble` refuses a lost packet, a reordered stream and two different
packets under one sequence count; an exact copy of a packet (a link-layer
retransmission) carries nothing new and is dropped (docs/uplink.md).
"""
from __future__ import annotations

import importlib.util
from dataclasses import dataclass

from .table import TableImageError

HEADER_LEN = 6
MAX_APID = 2046  # 2047 (all ones) is the idle packet's
SEQ_MODULO = 1 << 14  # the packet sequence count is 14 bits
MAX_DATA_LEN = 65536  # the packet data length field holds the length minus one in 16 bits
# Fits a packet in one 1024-byte TC transfer frame: 5-byte frame header, 1-byte
# segment header, 2-byte frame error control, 6-byte packet header.
DEFAULT_DATA_LEN = 1010


def available() -> bool:
    """The spacepackets library is installed."""
    return importlib.util.find_spec("spacepackets") is not None


def _sp():
    """The spacepackets module, imported when a command needs it (an optional extra)."""
    from spacepackets.ccsds import spacepacket

    return spacepacket


def is_stream(data: bytes) -> bool:
    """Starts as the packets `segment` writes: version 0, telecommand, no secondary header (first byte 0x10..0x17).

    A jetshape image starts 'J', a cFE file 'c'; a file that starts otherwise
    is read as an image, whose rules say what is wrong with it.
    """
    return len(data) >= HEADER_LEN and data[0] >> 3 == 0b00010


def packet_count(size: int, max_data: int) -> int:
    return max(1, -(-size // max_data))


def segment(data: bytes, apid: int, *, max_data: int = DEFAULT_DATA_LEN, first_count: int = 0) -> bytes:
    """`data` as a stream of telecommand packets of at most `max_data` data bytes; ValueError on a bad argument."""
    if not 0 <= apid <= MAX_APID:
        raise ValueError(f"APID must be in 0..{MAX_APID} (got {apid})")
    if not 1 <= max_data <= MAX_DATA_LEN:
        raise ValueError(f"packet data length must be in 1..{MAX_DATA_LEN} (got {max_data})")
    if not 0 <= first_count < SEQ_MODULO:
        raise ValueError(f"first sequence count must be in 0..{SEQ_MODULO - 1} (got {first_count})")
    n = packet_count(len(data), max_data)
    if not data or n > SEQ_MODULO:
        raise ValueError(f"{len(data)} bytes need {n} packets of {max_data} bytes; the sequence count "
                         f"tells at most {SEQ_MODULO} apart")
    sp = _sp()
    flags = sp.SequenceFlags
    out = bytearray()
    for i in range(n):
        chunk = data[i * max_data:(i + 1) * max_data]
        flag = (flags.UNSEGMENTED if n == 1 else flags.FIRST_SEGMENT if i == 0
                else flags.LAST_SEGMENT if i == n - 1 else flags.CONTINUATION_SEGMENT)
        header = sp.SpacePacketHeader(packet_type=sp.PacketType.TC, apid=apid,
                                      seq_count=(first_count + i) % SEQ_MODULO,
                                      data_len=len(chunk) - 1, seq_flags=flag)
        out += sp.SpacePacket(header, None, chunk).pack()
    return bytes(out)


@dataclass(frozen=True)
class Stream:
    """A reassembled packet stream."""

    apid: int
    first_count: int
    packets: int  # distinct packets
    duplicates: int  # exact copies dropped
    data: bytes

    def summary_dict(self) -> dict:
        return {"kind": "ccsds", "apid": self.apid, "first_sequence_count": self.first_count,
                "packets": self.packets, "duplicates_dropped": self.duplicates, "data_bytes": len(self.data)}

    def summary(self) -> str:
        dropped = f", {self.duplicates} exact duplicate{'s' if self.duplicates != 1 else ''} dropped" \
            if self.duplicates else ""
        return (f"CCSDS telecommand packets: APID {self.apid}, {self.packets} packet"
                f"{'s' if self.packets != 1 else ''} from sequence count {self.first_count}{dropped}, "
                f"{len(self.data)} bytes")


def _split(data: bytes):
    """(header, packet bytes) of every packet, in arrival order; TableImageError when the bytes are not packets."""
    sp = _sp()
    out, offset = [], 0
    while offset < len(data):
        if len(data) - offset < HEADER_LEN:
            raise TableImageError("E_CCSDS_TRUNCATED", f"{len(data) - offset} bytes after packet {len(out)}, "
                                                       f"less than a packet header")
        header = sp.SpacePacketHeader.unpack(data[offset:offset + HEADER_LEN])
        end = offset + header.packet_len
        if end > len(data):
            raise TableImageError("E_CCSDS_TRUNCATED", f"packet {len(out)} needs {header.packet_len} bytes, "
                                                       f"{len(data) - offset} left")
        if header.ccsds_version != 0 or header.packet_type != sp.PacketType.TC or header.sec_header_flag:
            raise TableImageError("E_CCSDS_HEADER", f"packet {len(out)}: version {header.ccsds_version}, type "
                                                    f"{header.packet_type.name}, secondary header "
                                                    f"{int(header.sec_header_flag)}; expected a version 0 "
                                                    f"telecommand without secondary header")
        if out and header.apid != out[0][0].apid:
            raise TableImageError("E_CCSDS_APID", f"packet {len(out)} has APID {header.apid}, the stream "
                                                  f"APID {out[0][0].apid}")
        out.append((header, bytes(data[offset:end])))
        offset = end
    return out


def reassemble(data: bytes) -> Stream:
    """The file a packet stream carries; TableImageError (status E_CCSDS_...) names why it cannot be trusted."""
    sp = _sp()
    flags = sp.SequenceFlags
    received = _split(data)
    if not received:
        raise TableImageError("E_CCSDS_TRUNCATED", "no packet")
    by_count, arrival, duplicates = {}, [], 0
    for i, (header, raw) in enumerate(received):
        seen = by_count.get(header.seq_count)
        if seen is None:
            by_count[header.seq_count] = (header, raw)
            arrival.append(header.seq_count)
        elif seen[1] == raw:
            duplicates += 1
        else:
            raise TableImageError("E_CCSDS_DUPLICATE", f"packet {i} reuses sequence count {header.seq_count} "
                                                       f"with other content")
    starts = [c for c in arrival if by_count[c][0].seq_flags in (flags.FIRST_SEGMENT, flags.UNSEGMENTED)]
    if not starts:
        raise TableImageError("E_CCSDS_LOST", "no first packet (sequence flags first or unsegmented): "
                                              "the first packet was lost")
    if len(starts) > 1:
        raise TableImageError("E_CCSDS_SEGMENT", f"first packets at sequence counts {starts[0]} and {starts[1]}: "
                                                 f"a stream carries one file")
    first = starts[0]
    if len(arrival) > 1 and by_count[first][0].seq_flags != flags.FIRST_SEGMENT:
        raise TableImageError("E_CCSDS_SEGMENT", f"sequence count {first} is flagged unsegmented in a stream of "
                                                 f"{len(arrival)} packets")
    offsets = sorted((c - first) % SEQ_MODULO for c in arrival)
    missing = sorted(set(range(offsets[-1] + 1)) - set(offsets))
    if missing:
        raise TableImageError("E_CCSDS_LOST", f"packet with sequence count {(first + missing[0]) % SEQ_MODULO} "
                                              f"missing ({len(missing)} lost)")
    last = by_count[(first + offsets[-1]) % SEQ_MODULO][0].seq_flags
    if last not in (flags.LAST_SEGMENT, flags.UNSEGMENTED):
        raise TableImageError("E_CCSDS_LOST", f"the stream ends at sequence count {(first + offsets[-1]) % SEQ_MODULO}"
                              f" without its last packet")
    for i, count in enumerate(arrival):
        expected = (first + i) % SEQ_MODULO
        if count != expected:
            raise TableImageError("E_CCSDS_ORDER", f"packet {i} has sequence count {count}, expected {expected}: "
                                                   f"packets out of order")
    for i, count in enumerate(arrival[1:-1], start=1):
        if by_count[count][0].seq_flags != flags.CONTINUATION_SEGMENT:
            raise TableImageError("E_CCSDS_SEGMENT", f"packet {i} (sequence count {count}) is flagged "
                                                     f"{by_count[count][0].seq_flags.name}, expected a continuation")
    payload = b"".join(by_count[c][1][HEADER_LEN:] for c in arrival)
    return Stream(received[0][0].apid, first, len(arrival), duplicates, payload)
