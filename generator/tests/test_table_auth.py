"""Authenticated table images (format v2) and key files.

The MAC is checked against an HMAC-SHA-256 computed here from the bytes the
format says it covers, not through the module under test.
"""
from __future__ import annotations

import hashlib
import hmac
import os
import stat
from dataclasses import replace

import pytest

from jetshape.image import table as T
from jetshape_testing import vectors as V

VALID = {v.name: v for v in V.build_vectors()}
SIGNED = VALID["auth_valid"]


def _recrc(data: bytes) -> bytes:
    return data[:-4] + T.crc32(data[:-4]).to_bytes(4, "big")


def test_v2_layout_and_mac():
    data = SIGNED.data
    n = len(V.VALID_EDGES)
    assert len(data) == 48 + 8 * n + 32 + 4
    assert data[4:6] == b"\x00\x02" and data[6:8] == b"\x00\x00"
    assert int.from_bytes(data[12:16], "big") == len(data)
    assert int.from_bytes(data[44:48], "big") == V.KEY.key_id
    body = data[:48 + 8 * n]
    assert data[48 + 8 * n:-4] == hmac.new(V.KEY.secret, body, hashlib.sha256).digest()
    assert data[-4:] == (T.crc32(data[:-4])).to_bytes(4, "big")
    # the same table as v1, but for the header words that say v2
    v1 = VALID["valid"].data
    assert body[:4] == v1[:4] and body[16:44] == v1[16:44] and body[48:] == v1[48:-4]


def test_decode_v2_round_trip():
    img = T.decode(SIGNED.data)
    assert img.format_major == 2 and img.key_id == V.KEY.key_id and img.authenticated
    assert img.edges == V.VALID_EDGES
    assert T.encode(img, V.KEY) == SIGNED.data
    with pytest.raises(ValueError, match="needs that key"):
        T.encode(img)
    with pytest.raises(ValueError, match="needs that key"):
        T.encode(img, V.OTHER_KEY)


def test_every_single_bit_flip_of_mac_or_body_is_rejected():
    """Even with the CRC recomputed (as a forger would), no flip passes; behind the
    format fields every flip is caught by the MAC itself."""
    data = SIGNED.data
    records_from, mac_to = 48, len(data) - 4
    statuses = set()
    for byte in range(mac_to):
        for bit in range(8):
            b = bytearray(data)
            b[byte] ^= 1 << bit
            forged = _recrc(bytes(b))
            status = T.validate(forged, V.LIMITS, V.FLOOR, V.KEY)
            assert status != "OK", (byte, bit)
            behind_format = byte >= records_from or byte in range(16, 40)  # ids .. duration, records, MAC
            if behind_format:
                assert status == "E_MAC", (byte, bit, status)
            statuses.add(status)
            # and without the recomputed CRC the CRC catches those first
            plain = T.validate(bytes(b), V.LIMITS, V.FLOOR, V.KEY)
            assert plain != "OK" and (plain == "E_CRC" or not behind_format), (byte, bit, plain)
    assert "E_KEY_UNKNOWN" in statuses  # flips of the key id name a key not on board


def test_unknown_key_and_missing_key():
    assert T.validate(SIGNED.data, V.LIMITS, V.FLOOR) == "E_KEY_UNKNOWN"
    assert T.validate(SIGNED.data, V.LIMITS, V.FLOOR, V.OTHER_KEY) == "E_KEY_UNKNOWN"
    assert T.validate(SIGNED.data, V.LIMITS, V.FLOOR, V.WRONG_SECRET) == "E_MAC"
    status, reason = T.validation_result(SIGNED.data, V.LIMITS, V.FLOOR, V.OTHER_KEY)
    assert "key id 9" in reason and "key id 10" in reason


def test_policy_requires_authentication():
    plain = VALID["valid"].data
    assert T.validate(plain, V.LIMITS, V.FLOOR) == "OK"
    assert T.validate(plain, V.LIMITS_AUTH, V.FLOOR) == "E_UNAUTHENTICATED"
    assert T.validate(SIGNED.data, V.LIMITS_AUTH, V.FLOOR, V.KEY) == "OK"
    # the policy comes after the format rules and before every content rule
    assert T.validate(VALID["crc_flipped"].data, V.LIMITS_AUTH, V.FLOOR) == "E_CRC"
    assert T.validate(VALID["wrong_spacecraft"].data, V.LIMITS_AUTH, V.FLOOR) == "E_UNAUTHENTICATED"


def test_downgrade_by_stripping_the_mac_is_refused():
    n = len(V.VALID_EDGES)
    body = bytearray(SIGNED.data[:48 + 8 * n])
    body[4:6] = b"\x00\x01"
    body[12:16] = (len(body) + 4).to_bytes(4, "big")
    stripped = _recrc(bytes(body) + b"\0\0\0\0")
    assert T.validate(stripped, V.LIMITS, V.FLOOR) == "E_RESERVED"  # the key id is left at 44
    body[44:48] = b"\0\0\0\0"
    relabelled = _recrc(bytes(body) + b"\0\0\0\0")
    assert relabelled == VALID["valid"].data
    assert T.validate(relabelled, V.LIMITS_AUTH, V.FLOOR) == "E_UNAUTHENTICATED"


def test_write_image_with_key_writes_v2(tmp_path):
    path = tmp_path / "t.bin"
    data = T.write_image(path, V.VALID_EDGES, spacecraft_id=42, table_id=7, version=5,
                         thruster_config_id=3, tick_rate_hz=1000, key=V.KEY,
                         limits=V.LIMITS_AUTH, active_version=4)
    assert data == SIGNED.data == path.read_bytes()
    with pytest.raises(T.TableImageError) as e:
        T.write_image(tmp_path / "u.bin", V.VALID_EDGES, spacecraft_id=42, table_id=7, version=5,
                      thruster_config_id=3, tick_rate_hz=1000, limits=V.LIMITS_AUTH)
    assert e.value.status == "E_UNAUTHENTICATED"
    assert not (tmp_path / "u.bin").exists()


# --------------------------------------------------------------------------
# Key files
# --------------------------------------------------------------------------


def test_key_file_round_trip_and_owner_only(tmp_path):
    key = T.generate_key(77)
    assert len(key.secret) == 32 and key != T.generate_key(77)
    path = tmp_path / "k.toml"
    T.write_key(path, key)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert T.load_key(path) == key
    assert key.secret.hex() not in repr(key)


@pytest.mark.skipif(os.name != "posix", reason="POSIX permissions")
def test_key_file_readable_by_others_is_refused(tmp_path):
    path = tmp_path / "k.toml"
    T.write_key(path, V.KEY)
    path.chmod(0o644)
    with pytest.raises(T.KeyFileError) as e:
        T.load_key(path)
    assert e.value.field == "file" and "chmod 600" in str(e.value)


@pytest.mark.parametrize("text, field", [
    ('key_id = 1\n', "secret"),
    ('secret = "' + "ab" * 32 + '"\n', "key_id"),
    ('key_id = 1\nsecret = "' + "ab" * 31 + '"\n', "secret"),      # 31 bytes
    ('key_id = 1\nsecret = "' + "ab" * 65 + '"\n', "secret"),      # 65 bytes
    ('key_id = 1\nsecret = "' + "zz" * 32 + '"\n', "secret"),      # not hex
    ('key_id = 1\nsecret = 5\n', "secret"),
    ('key_id = -1\nsecret = "' + "ab" * 32 + '"\n', "key_id"),
    ('key_id = 4294967296\nsecret = "' + "ab" * 32 + '"\n', "key_id"),
    ('key_id = true\nsecret = "' + "ab" * 32 + '"\n', "key_id"),
    ('key_id = 1.0\nsecret = "' + "ab" * 32 + '"\n', "key_id"),
    ('key_id = 1\nsecret = "' + "ab" * 32 + '"\nkey = 2\n', "key"),
    ('key_id = = 1\n', "file"),
])
def test_bad_key_files_name_the_field(tmp_path, text, field):
    path = tmp_path / "k.toml"
    path.write_text(text)
    path.chmod(0o600)
    with pytest.raises(T.KeyFileError) as e:
        T.load_key(path)
    assert e.value.field == field
    assert isinstance(e.value, ValueError)


def test_missing_or_non_utf8_key_file(tmp_path):
    with pytest.raises(T.KeyFileError, match="cannot read"):
        T.load_key(tmp_path / "missing.toml")
    path = tmp_path / "k.toml"
    path.write_bytes(b"\xff\xfe")
    path.chmod(0o600)
    with pytest.raises(T.KeyFileError) as e:
        T.load_key(path)
    assert e.value.field == "file"


def test_key_sizes():
    T.TableKey(0, bytes(32))
    T.TableKey(2**32 - 1, bytes(64))
    for size in (0, 16, 31, 65):
        with pytest.raises(ValueError):
            T.TableKey(1, bytes(size))
    with pytest.raises(ValueError):
        T.TableKey(2**32, bytes(32))
    with pytest.raises(ValueError):
        replace(V.KEY, secret="not bytes")
