"""`jetshape uplink` and `jetshape inspect`: the ground side of the table image."""
import json

import pytest

from jetshape import cli
from jetshape.image import table
from jetshape.model import spec as spec_mod
from jetshape.schedule.quantize import quantize
from jetshape.solver.solve import solve
from conftest import EXAMPLES

IDS = ["--spacecraft-id", "7", "--table-id", "1", "--version", "3", "--thruster-config", "0x22"]


@pytest.mark.parametrize("name", ["paper_case1_robust", "paper_case2_robust"])
def test_uplink_writes_the_quantized_schedule_and_it_passes_on_board_rules(tmp_path, capsys, name):
    image, limits = tmp_path / "t.bin", tmp_path / "limits.json"
    spec_file = EXAMPLES / f"{name}.toml"
    assert cli.main(["uplink", str(spec_file), "-o", str(image), "--limits-out", str(limits), *IDS]) == 0
    decoded = table.decode(image.read_bytes())
    spec = spec_mod.load(spec_file)
    schedule = quantize(spec, solve(spec))
    assert decoded.edges == tuple(zip(schedule.ticks, schedule.masks))
    assert (decoded.spacecraft_id, decoded.table_id, decoded.version, decoded.thruster_config_id) == (7, 1, 3, 0x22)
    assert decoded.tick_rate_hz == spec.timing.tick_rate
    lim = table.OnboardLimits.from_dict(json.loads(limits.read_text()))
    assert table.validate(image.read_bytes(), lim, active_version=2) == "OK"
    assert table.validate(image.read_bytes(), lim, active_version=3) == "E_VERSION_REPLAY"
    capsys.readouterr()
    assert cli.main(["inspect", str(image), "--limits", str(limits)]) == 0
    assert "status             OK" in capsys.readouterr().out
    assert cli.main(["inspect", str(image), "--limits", str(limits), "--active-version", "3"]) == 3


def test_two_sided_limits_forbid_opposing_jets(tmp_path):
    limits = tmp_path / "limits.json"
    spec_file = EXAMPLES / "paper_case1_robust.toml"
    assert cli.main(["uplink", str(spec_file), "-o", str(tmp_path / "t.bin"), "--limits-out", str(limits), *IDS]) == 0
    lim = json.loads(limits.read_text())
    spec = spec_mod.load(spec_file)
    pos = {j.bit for j in spec.jets.jets if j.side == 1}
    neg = {j.bit for j in spec.jets.jets if j.side == -1}
    assert {tuple(p) for p in lim["forbidden_pairs"]} == {(min(a, b), max(a, b)) for a in pos for b in neg}


def test_inspect_rejects_a_flipped_bit(tmp_path, capsys):
    image = tmp_path / "t.bin"
    assert cli.main(["uplink", str(EXAMPLES / "paper_case1.toml"), "-o", str(image), *IDS]) == 0
    data = bytearray(image.read_bytes())
    data[60] ^= 0x10
    image.write_bytes(bytes(data))
    capsys.readouterr()
    assert cli.main(["inspect", str(image)]) == 3
    assert "E_CRC" in capsys.readouterr().out


@pytest.mark.parametrize("bad", [["--version", "-1"], ["--table-id", "4294967296"]])
def test_uplink_bad_ids_exit_2_and_write_nothing(tmp_path, bad):
    args = dict(zip(IDS[::2], IDS[1::2]))
    args.update(dict([bad]))
    flat = [x for kv in args.items() for x in kv]
    with pytest.raises(SystemExit) as e:
        cli.main(["uplink", str(EXAMPLES / "paper_case1.toml"), "-o", str(tmp_path / "t.bin"), *flat])
    assert e.value.code == 2
    assert list(tmp_path.iterdir()) == []


def test_uplink_needs_the_generation_sections(tmp_path, capsys):
    spec_file = tmp_path / "s.toml"
    spec_file.write_text((EXAMPLES / "chain4_robust.toml").read_text())
    assert cli.main(["uplink", str(spec_file), "-o", str(tmp_path / "t.bin"), *IDS]) == 2
    assert "section is required" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


def test_many_opposing_jets_fit_the_on_board_limits(tmp_path):
    """5 positive x 4 negative jets make 20 opposing pairs; the store holds up to 16 x 16."""
    from jetshape.image.uplink import limits_for

    text = (EXAMPLES / "paper_case1_robust.toml").read_text()
    jets = text[text.index("[jets]"):text.index("[output]")]
    text = text.replace(jets, "[jets]\n"
                        'positive = ["p0", "p1", "p2", "p3", "p4"]\n'
                        'negative = ["n0", "n1", "n2", "n3"]\n'
                        "positive_bits = [0, 2, 4, 6, 8]\n"
                        "negative_bits = [1, 3, 5, 7]\n\n")
    spec_file = tmp_path / "nine_jets.toml"
    spec_file.write_text(text)
    spec = spec_mod.load(spec_file)
    schedule = quantize(spec, solve(spec))
    limits = limits_for(spec, 7, 1, 0x22)
    assert len(limits.forbidden_pairs) == 20 and limits.problems() == []
    image = tmp_path / "t.bin"
    table.write_image(image, zip(schedule.ticks, schedule.masks), spacecraft_id=7, table_id=1, version=3,
                      thruster_config_id=0x22, tick_rate_hz=schedule.tick_rate, limits=limits)
    assert table.validate(image.read_bytes(), limits, 2) == "OK"
    # the worst two-sided case, 16 x 16 jets, fits as well
    widest = table.OnboardLimits(spacecraft_id=7, table_id=1, thruster_config_id=0x22, tick_rate_hz=1000,
                                 max_edges=16, jet_count=32, allowed_masks=(0x5555_5555, 0xAAAA_AAAA),
                                 forbidden_pairs=tuple((a, b) for a in range(0, 32, 2) for b in range(1, 32, 2)))
    assert len(widest.forbidden_pairs) == 256 and widest.problems() == []


def test_keygen_uplink_and_inspect_with_a_key_file(tmp_path, capsys):
    """An authenticated (v2) image end to end: a new key, the signed image, its MAC checked, a forged one refused."""
    key, other, image, limits = tmp_path / "k.toml", tmp_path / "other.toml", tmp_path / "t.bin", tmp_path / "l.json"
    assert cli.main(["keygen", "--key-id", "5", "-o", str(key)]) == 0
    assert key.stat().st_mode & 0o777 == 0o600 and table.load_key(key).key_id == 5
    assert cli.main(["keygen", "--key-id", "5", "-o", str(key)]) == 2  # never overwritten
    assert cli.main(["keygen", "--key-id", "5", "-o", str(other)]) == 0
    spec_file = str(EXAMPLES / "paper_case1.toml")
    assert cli.main(["uplink", spec_file, "-o", str(image), "--limits-out", str(limits), "--key-file", str(key), *IDS]) == 0
    data = image.read_bytes()
    assert table.decode(data).format_major == table.FORMAT_V2
    capsys.readouterr()
    assert cli.main(["inspect", str(image), "--limits", str(limits), "--key-file", str(key)]) == 0
    assert "status             OK" in capsys.readouterr().out
    assert cli.main(["inspect", str(image), "--limits", str(limits), "--key-file", str(other)]) == 3  # same id, other secret
    assert "E_MAC" in capsys.readouterr().out
    assert cli.main(["inspect", str(image), "--limits", str(limits)]) == 3
    assert "E_KEY_UNKNOWN" in capsys.readouterr().out


def _spec_requiring_authentication(tmp_path):
    spec_file = tmp_path / "auth.toml"
    spec_file.write_text((EXAMPLES / "paper_case1.toml").read_text() + "require_authentication = true\n")
    return spec_file


def test_uplink_with_a_key_writes_limits_that_refuse_v1(tmp_path):
    """--key-file authenticates the image and its limits then require authentication: no downgrade to v1."""
    key, image, limits = tmp_path / "k.toml", tmp_path / "t.bin", tmp_path / "l.json"
    plain, plain_limits = tmp_path / "plain.bin", tmp_path / "plain.json"
    assert cli.main(["keygen", "--key-id", "5", "-o", str(key)]) == 0
    spec_file = str(EXAMPLES / "paper_case1.toml")
    assert cli.main(["uplink", spec_file, "-o", str(image), "--limits-out", str(limits), "--key-file", str(key), *IDS]) == 0
    assert cli.main(["uplink", spec_file, "-o", str(plain), "--limits-out", str(plain_limits), *IDS]) == 0
    lim = table.load_limits(limits)
    assert lim.require_authentication is True
    assert table.load_limits(plain_limits).require_authentication is False
    assert table.validate(image.read_bytes(), lim, 2, table.load_key(key)) == "OK"
    assert table.validate(plain.read_bytes(), lim, 2) == "E_UNAUTHENTICATED"


def test_spec_requiring_authentication(tmp_path, capsys):
    """[output] require_authentication: uplink needs a key, and the generated limits require it."""
    from jetshape.image.uplink import limits_for

    spec_file = _spec_requiring_authentication(tmp_path)
    image = tmp_path / "t.bin"
    spec = spec_mod.load(spec_file)
    assert spec.require_authentication is True
    assert spec_mod.load(EXAMPLES / "paper_case1.toml").require_authentication is False
    assert limits_for(spec, 7, 1, 0x22).require_authentication is True
    assert cli.main(["generate", str(spec_file), "-o", str(tmp_path / "gen")]) == 0
    capsys.readouterr()
    assert ".require_authentication = 1u \\\n" in (tmp_path / "gen" / f"{spec.prefix}_config.h").read_text()
    assert cli.main(["uplink", str(spec_file), "-o", str(image), *IDS]) == 2
    err = capsys.readouterr().err
    assert "--key-file" in err and "require_authentication" in err and len(err.strip().splitlines()) == 1
    assert not image.exists()
    bad = tmp_path / "bad.toml"
    bad.write_text((EXAMPLES / "paper_case1.toml").read_text() + "require_authentication = 1\n")
    with pytest.raises(spec_mod.SpecError) as e:
        spec_mod.load(bad)
    assert e.value.path == "output.require_authentication"


def test_generate_require_authentication_option(tmp_path):
    """generate --require-authentication (the CMake option REQUIRE_AUTHENTICATION) makes
    <PREFIX>_TABLE_LIMITS require authenticated images whatever the spec says."""
    out = tmp_path / "out"
    assert cli.main(["generate", str(EXAMPLES / "paper_case1.toml"), "-o", str(out), "--require-authentication"]) == 0
    assert ".require_authentication = 1u" in (out / "pc1_config.h").read_text()
    plain = tmp_path / "plain"
    assert cli.main(["generate", str(EXAMPLES / "paper_case1.toml"), "-o", str(plain)]) == 0
    assert ".require_authentication = 0u" in (plain / "pc1_config.h").read_text()


def test_inspect_uses_a_key_given_without_limits(tmp_path, capsys):
    """A key given is always used: without --limits, inspect checks the MAC (a forged zero MAC is
    invalid) and refuses an unauthenticated image, which the key cannot vouch for."""
    key, image, plain = tmp_path / "k.toml", tmp_path / "t.bin", tmp_path / "plain.bin"
    assert cli.main(["keygen", "--key-id", "5", "-o", str(key)]) == 0
    spec_file = str(EXAMPLES / "paper_case1.toml")
    assert cli.main(["uplink", spec_file, "-o", str(image), "--key-file", str(key), *IDS]) == 0
    assert cli.main(["uplink", spec_file, "-o", str(plain), *IDS]) == 0
    data = image.read_bytes()
    body = data[:len(data) - table.MAC_LEN - table.CRC_LEN]
    forged = body + bytes(table.MAC_LEN)
    forged_file = tmp_path / "forged.bin"
    forged_file.write_bytes(forged + table.crc32(forged).to_bytes(4, "big"))
    capsys.readouterr()
    assert cli.main(["inspect", str(forged_file), "--key-file", str(key), "--json"]) == 3
    found = json.loads(capsys.readouterr().out)
    assert (found["valid"], found["status"]) == (False, "E_MAC")
    assert cli.main(["inspect", str(forged_file)]) == 0  # no key: the format rules only, as documented
    assert cli.main(["inspect", str(image), "--key-file", str(key)]) == 0
    capsys.readouterr()
    assert cli.main(["inspect", str(plain), "--key-file", str(key)]) == 3
    assert "E_UNAUTHENTICATED" in capsys.readouterr().out
    # with limits that do not require it, a key still means the image must be authenticated
    limits = tmp_path / "l.json"
    assert cli.main(["uplink", spec_file, "-o", str(tmp_path / "p2.bin"), "--limits-out", str(limits), *IDS]) == 0
    assert cli.main(["inspect", str(plain), "--limits", str(limits), "--key-file", str(key)]) == 3
    assert cli.main(["inspect", str(plain), "--limits", str(limits)]) == 0


def test_a_bad_key_file_is_exit_2_before_anything_is_solved(tmp_path, capsys):
    key, image = tmp_path / "k.toml", tmp_path / "t.bin"
    key.write_text('key_id = 1\nsecret = "00"\n')
    key.chmod(0o600)
    assert cli.main(["uplink", str(EXAMPLES / "paper_case1.toml"), "-o", str(image), "--key-file", str(key), *IDS]) == 2
    assert "secret" in capsys.readouterr().err and not image.exists()
    key.chmod(0o644)
    assert cli.main(["inspect", str(image), "--key-file", str(key)]) == 2
    assert "chmod 600" in capsys.readouterr().err


LIMITS_PRINTER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "jet_table.h"
#include "PREFIX_config.h"

static uint8_t image[JET_TABLE_IMAGE_MAX];

/* The limits of the config header's initializer, as JSON, and the status of the image argv[1] under them. */
int main(int argc, char **argv)
{
    static const jet_table_limits_t l = UPPER_TABLE_LIMITS(7u, 1u, 0x22u);
    FILE *f;
    size_t n;
    uint32_t i;
    if (argc != 2 || (f = fopen(argv[1], "rb")) == NULL) {
        return 1;
    }
    n = fread(image, 1u, sizeof image, f);
    fclose(f);
    printf("{\"spacecraft_id\": %u, \"table_id\": %u, \"thruster_config_id\": %u, \"tick_rate_hz\": %u,"
           " \"max_edges\": %u, \"jet_count\": %u, \"allowed_masks\": [",
           l.spacecraft_id, l.table_id, l.thruster_config_id, l.tick_rate_hz, l.max_edges, l.jet_count);
    for (i = 0u; i < l.allowed_mask_count; ++i) {
        printf("%s%u", i ? ", " : "", l.allowed_mask[i]);
    }
    printf("], \"forbidden_pairs\": [");
    for (i = 0u; i < l.forbidden_pair_count; ++i) {
        printf("%s[%u, %u]", i ? ", " : "", l.forbidden_pair[i].a, l.forbidden_pair[i].b);
    }
    printf("], \"min_on_ticks\": %u, \"min_off_ticks\": %u, \"max_duration_ticks\": %u,"
           " \"require_authentication\": %s, \"status\": \"%s\"}\n",
           l.min_on_ticks, l.min_off_ticks, l.max_duration_ticks, l.require_authentication ? "true" : "false",
           jet_table_status_name(jet_table_validate(image, n, &l, 2u)));
    return 0;
}
"""


@pytest.mark.parametrize("name", ["paper_case1_robust", "paper_case2_robust"])
def test_generated_limits_initializer_is_what_limits_out_writes(tmp_path, name):
    """<PREFIX>_TABLE_LIMITS of the config header, compiled, equals `uplink --limits-out` field by field,
    and the uplinked image passes jet_table_validate under it."""
    import shutil
    import subprocess

    from conftest import ROOT

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    # The limits are what is compared; the [onboard] envelope is checked on a coarse grid (test_envelope.py's matter).
    spec_file = tmp_path / f"{name}.toml"
    spec_file.write_text((EXAMPLES / f"{name}.toml").read_text().replace("[onboard]\n", "[onboard]\nverify_grid = 3\n"))
    out, image, limits = tmp_path / "gen", tmp_path / "t.bin", tmp_path / "limits.json"
    assert cli.main(["generate", str(spec_file), "-o", str(out), "--no-bound"]) == 0
    assert cli.main(["uplink", str(spec_file), "-o", str(image), "--limits-out", str(limits), "--no-bound", *IDS]) == 0
    prefix = spec_mod.load(spec_file).prefix
    src = tmp_path / "print_limits.c"
    src.write_text(LIMITS_PRINTER.replace("PREFIX", prefix).replace("UPPER", prefix.upper()))
    firmware = ROOT / "firmware"
    exe = tmp_path / "print_limits"
    subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Wshadow", "-Werror",
                    f"-I{firmware}", f"-I{out}", str(src), *map(str, sorted(firmware.glob("jet_*.c"))), "-o", str(exe)],
                   check=True)
    printed = json.loads(subprocess.run([str(exe), str(image)], check=True, capture_output=True, text=True).stdout)
    assert printed.pop("status") == "OK"
    assert printed == json.loads(limits.read_text())
