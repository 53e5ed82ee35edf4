"""What the command line says: --help's exit statuses, sample counts, usage errors, jet names in inspect."""
import json

import pytest

from conftest import EXAMPLES
from jetshape import cli
from jetshape.image import table
from jetshape.campaigns.cluster import IN_PROCESS


@pytest.mark.parametrize("argv", [["--help"], ["solve", "--help"], ["inspect", "--help"]])
def test_help_lists_the_exit_statuses(capsys, argv):
    with pytest.raises(SystemExit) as e:
        cli.main(argv)
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert "exit status:" in out
    for status, words in ((0, "done"), (2, "bad spec, usage, input or output path"), (3, "a required check failed"),
                          (4, "no shippable solution"), (130, "stopped by SIGINT"), (141, "standard output went away")):
        assert any(line.split()[:1] == [str(status)] and words in line for line in out.splitlines()), (status, out)


@pytest.mark.parametrize("text, value", [("100000", 100000), ("1e5", 100000), ("2.5e3", 2500), ("1E2", 100)])
def test_a_sample_count_may_be_an_integer_valued_float_literal(text, value):
    assert cli._samples(text) == value


@pytest.mark.parametrize("text", ["1.5", "0", "1e10", "nan", "inf", "-1e3", "lots"])
def test_other_sample_counts_exit_2_naming_the_option(capsys, text):
    with pytest.raises(SystemExit) as e:
        cli.main(["montecarlo", str(EXAMPLES / "paper_case1.toml"), f"--samples={text}"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "--samples" in err and "must be an integer 1 .. 1000000000" in err


def test_montecarlo_runs_with_samples_written_as_1e3(capsys):
    assert cli.main(["montecarlo", str(EXAMPLES / "paper_case1.toml"), "--samples", "1e3", "--json",
                     "--scheduler", IN_PROCESS, "--no-progress"]) == 0
    assert json.loads(capsys.readouterr().out)["samples"] == 1000


def test_a_duplicate_vary_key_is_a_usage_error(tmp_path, capsys):
    out = tmp_path / "family"
    argv = ["sweep", str(EXAMPLES / "paper_case1.toml"), "--vary", "plant.springs=1:2:2", "--vary",
            "plant.springs=1:3:2", "-o", str(out), "--scheduler", IN_PROCESS]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert "jetshape: usage error: --vary: names a key twice" in err and "spec error" not in err


def _image(tmp_path):
    image = table.TableImage(spacecraft_id=1, table_id=1, version=1, thruster_config_id=1, tick_rate_hz=100,
                             edges=((0, 0b01), (71, 0b10), (166, 0b01), (293, 0b10), (421, 0)))
    path = tmp_path / "table.bin"
    path.write_bytes(table.encode(image))
    return path


def test_inspect_names_the_jets_from_the_spec(tmp_path, capsys):
    image = _image(tmp_path)
    assert cli.main(["inspect", str(image), "--jets", str(EXAMPLES / "paper_case1.toml")]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines() if line.strip()[:1].isdigit()]
    assert [r[-2:] for r in rows[:2]] == [["thr_pos", "(0)"], ["thr_neg", "(1)"]]
    assert rows[-1][-1] == "-"


def test_inspect_names_the_jets_from_a_manifest_and_in_json(tmp_path, capsys):
    image = _image(tmp_path)
    manifest = tmp_path / "manifest.json"
    manifest.write_text(json.dumps({"jets": [{"name": "thr_a", "bit": 0}, {"name": "thr_b", "bit": 1}]}))
    assert cli.main(["inspect", str(image), "--jets", str(manifest), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["jet_names"] == {"0": "thr_a", "1": "thr_b"}
    assert cli.main(["inspect", str(image)]) == 0  # without names: the bits
    assert "  0x00000001  0\n" in capsys.readouterr().out


@pytest.mark.parametrize("content, suffix, words", [
    ("{}", ".json", "has no \"jets\" list"),
    ("[plant]\n", ".toml", "has no [jets] section"),
    ('{"jets": [{"name": "a", "bit": 40}]}', ".json", "a bit must be 0 .. 31"),
    ('{"jets": [{"name": "a", "bit": 1}, {"name": "b", "bit": 1}]}', ".json", "names bit 1 twice"),
    ("not json", ".json", "is not valid JSON"),
])
def test_a_bad_jets_file_exits_2_naming_it(tmp_path, capsys, content, suffix, words):
    bad = tmp_path / f"jets{suffix}"
    bad.write_text(content)
    assert cli.main(["inspect", str(_image(tmp_path)), "--jets", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"--jets {bad}:" in err and words in err


def test_inspect_with_jet_names_loads_no_solver_numerics(tmp_path):
    from test_cli import _loaded_by

    assert _loaded_by(["inspect", str(_image(tmp_path)), "--jets", str(EXAMPLES / "paper_case1.toml")]) == set()
