"""Input files (spec, image, limits, key) that are not what they should be: refused at once in one line, exit 2.

Each command runs in its own process with a time limit, because the failure
these tests guard against is a command that never returns (a named pipe
nobody writes to) or reads until memory runs out (/dev/zero, a 3 GB sparse
file).
"""
import json
import os
import subprocess
import sys

import pytest

from conftest import EXAMPLES
from jetshape import cli
from jetshape_testing import vectors

SPEC = EXAMPLES / "paper_case1.toml"
IDS = ["--spacecraft-id", "7", "--table-id", "1", "--version", "3", "--thruster-config", "0x22"]
LIMIT_S = 60  # far above the second or two a refusal takes; a hang is what it catches


def jetshape(*argv, cwd=None):
    """(exit status, stderr) of `python -m jetshape argv` in a new process, killed after LIMIT_S."""
    try:
        p = subprocess.run([sys.executable, "-m", "jetshape", *map(str, argv)], capture_output=True, text=True,
                           timeout=LIMIT_S, cwd=cwd, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        pytest.fail(f"jetshape {' '.join(map(str, argv))} did not end within {LIMIT_S} s")
    return p.returncode, p.stderr


def _one_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.fixture(scope="module")
def bad_inputs(tmp_path_factory):
    """kind -> (path, words the refusal names)."""
    d = tmp_path_factory.mktemp("bad")
    os.mkfifo(d / "fifo")
    (d / "folder").mkdir()
    with open(d / "sparse", "wb") as f:
        f.truncate(3 << 30)  # 3 GB of holes: no disk used, but read() would return them all
    return {"a named pipe": (d / "fifo", "named pipe"), "/dev/zero": ("/dev/zero", "character device"),
            "/dev/urandom": ("/dev/urandom", "character device"), "a folder": (d / "folder", "a folder"),
            "a 3 GB sparse file": (d / "sparse", "larger than")}


@pytest.fixture(scope="module")
def image(tmp_path_factory):
    d = tmp_path_factory.mktemp("image")
    vectors.write_vectors(d)
    return next(p for p in sorted(d.iterdir()) if p.suffix == ".bin")


KINDS = ["a named pipe", "/dev/zero", "/dev/urandom", "a folder", "a 3 GB sparse file"]
ROLES = {
    "spec": lambda bad, image: ["solve", bad],
    "image": lambda bad, image: ["inspect", bad],
    "limits": lambda bad, image: ["inspect", image, "--limits", bad],
    "key file": lambda bad, image: ["inspect", image, "--key-file", bad],
}


@pytest.mark.parametrize("role", ROLES)
@pytest.mark.parametrize("kind", KINDS)
def test_an_input_that_is_not_a_regular_file_or_too_large_is_refused_at_once(bad_inputs, image, role, kind):
    path, words = bad_inputs[kind]
    rc, err = jetshape(*ROLES[role](path, image))
    line = _one_line(err)
    assert rc == 2 and str(path) in line and words in line, (rc, line)


@pytest.mark.parametrize("argv", [
    ["generate", "{bad}", "-o", "{tmp}/out"],
    ["uplink", "{bad}", "-o", "{tmp}/t.bin", *IDS],
    ["uplink", SPEC, "-o", "{tmp}/t.bin", *IDS, "--key-file", "{bad}"],
    ["report", "{bad}", "-o", "{tmp}/report"],
    ["montecarlo", "{bad}", "--samples", "10", "--scheduler", "in-process"],
    ["sweep", "{bad}", "--vary", "maneuver.final_position=1:2:2", "-o", "{tmp}/family", "--scheduler", "in-process"],
], ids=["generate", "uplink", "uplink --key-file", "report", "montecarlo", "sweep"])
def test_every_command_refuses_a_named_pipe_as_its_input(bad_inputs, tmp_path, argv):
    fifo = bad_inputs["a named pipe"][0]
    rc, err = jetshape(*(str(a).format(bad=fifo, tmp=tmp_path) for a in argv))
    line = _one_line(err)
    assert rc == 2 and "named pipe" in line, (rc, line)
    assert list(tmp_path.iterdir()) == []


def _run(capsys, *argv):
    rc = cli.main([str(a) for a in argv])
    return rc, _one_line(capsys.readouterr().err)


def test_a_deeply_nested_key_file_is_refused_in_one_line(tmp_path, capsys, image):
    key = tmp_path / "deep.key"
    key.write_text("secret = " + "[" * 2000 + "]" * 2000 + "\n")  # within the 4 KiB a key file may have
    key.chmod(0o600)
    rc, line = _run(capsys, "inspect", image, "--key-file", key)
    assert rc == 2 and "nested too deeply" in line, line


@pytest.mark.parametrize("text, words", [
    ("[" * 100_000 + "]" * 100_000, "nested too deeply"),
    ('{"spacecraft_id": 7, "table_id": 1, "spacecraft_id": 8}', "'spacecraft_id' appears twice"),
])
def test_a_limits_json_nested_too_deeply_or_with_a_key_twice_is_refused(tmp_path, capsys, image, text, words):
    limits = tmp_path / "limits.json"
    limits.write_text(text)
    rc, line = _run(capsys, "inspect", image, "--limits", limits)
    assert rc == 2 and words in line, line


def test_a_regular_limits_file_still_reads(tmp_path):
    """The refusals above are not a refusal of everything: a good limits file reads back as written."""
    from jetshape.image import table

    limits = tmp_path / "limits.json"
    limits.write_text(json.dumps(vectors.LIMITS.to_dict()))
    assert table.load_limits(limits) == vectors.LIMITS
