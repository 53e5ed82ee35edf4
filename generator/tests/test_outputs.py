"""Output paths of every command that writes: refused in one line with exit 2 before
anything is solved, written all or none, never replacing an input, a device or a
folder jetshape did not write; generate owns the generated files of its folder."""
import hashlib
import json
import os
import stat
from pathlib import Path

import pytest

from jetshape import cli
from jetshape.util import outputs
from conftest import EXAMPLES

SPEC = EXAMPLES / "paper_case1.toml"  # the fastest example with [timing], [jets], [output]
IDS = ["--spacecraft-id", "7", "--table-id", "1", "--version", "3", "--thruster-config", "0x22"]
GENERATED = {"pc1_table.c", "pc1_table.h", "pc1_config.h", "manifest.json"}


def run(capsys, *argv):
    """(exit status, stderr) of one command; the message must be one line, no traceback."""
    capsys.readouterr()
    try:
        rc = cli.main([str(a) for a in argv])
    except SystemExit as e:
        rc = e.code
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return rc, err


def tree(root: Path) -> dict:
    """Every path under root (hidden ones too) with its content or kind: what 'nothing written' compares."""
    out = {}
    for p in sorted(root.rglob("*")):
        st = os.lstat(p)
        out[str(p.relative_to(root))] = p.read_bytes() if stat.S_ISREG(st.st_mode) else stat.S_IFMT(st.st_mode)
    return out


# Commands writing a file, given the target.
FILE_COMMANDS = {
    "solve": lambda tmp, target: ["solve", SPEC, "--json", "-o", target],
    "uplink": lambda tmp, target: ["uplink", SPEC, "-o", target, *IDS],
    "uplink --limits-out": lambda tmp, target: ["uplink", SPEC, "-o", tmp / "t.bin", *IDS, "--limits-out", target],
}
# Commands writing a folder, given the target.
FOLDER_COMMANDS = {
    "generate": lambda tmp, target: ["generate", SPEC, "-o", target],
    "report": lambda tmp, target: ["report", SPEC, "-o", target],
}


def _setup_file_target(tmp: Path, case: str) -> tuple[Path, str]:
    """A bad file target and the words its refusal must contain."""
    if case == "missing folder":
        return tmp / "missing" / "out", "does not exist"
    if case == "a folder":
        (tmp / "adir").mkdir()
        (tmp / "adir" / "keep.txt").write_text("mine")
        return tmp / "adir", "is a folder"
    if case == "symbolic link":
        (tmp / "real.txt").write_text("mine")
        (tmp / "link").symlink_to(tmp / "real.txt")
        return tmp / "link", "symbolic link"
    if case == "named pipe":
        os.mkfifo(tmp / "fifo")
        return tmp / "fifo", "named pipe"
    if case == "below a file":
        (tmp / "afile").write_text("mine")
        return tmp / "afile" / "out", "not a folder"
    if case == "a file with a slash":  # names a folder; Path() would drop the slash and replace the file
        (tmp / "afile").write_text("mine")
        return f"{tmp / 'afile'}/", "is not a file name"
    if case == "empty":
        return "", "an empty path"
    raise AssertionError(case)


@pytest.mark.parametrize("case", ["missing folder", "a folder", "symbolic link", "named pipe", "below a file",
                                  "a file with a slash", "empty"])
@pytest.mark.parametrize("command", FILE_COMMANDS)
def test_bad_file_target_exits_2_in_one_line_and_writes_nothing(tmp_path, capsys, monkeypatch, command, case):
    monkeypatch.chdir(tmp_path)  # where an empty path would write
    target, words = _setup_file_target(tmp_path, case)
    before = tree(tmp_path)
    rc, err = run(capsys, *FILE_COMMANDS[command](tmp_path, target))
    assert rc == 2, err
    assert err.count("\n") == 1 and err.startswith(f"jetshape: cannot write {target or repr('')}: ") and words in err, err
    assert tree(tmp_path) == before


@pytest.fixture
def device(tmp_path_factory):
    """A character device to aim at: as root (who could rename a file over /dev/full) a
    node made for the test, so a regression replaces that node and not the system's."""
    if os.geteuid() != 0:
        return Path("/dev/full")
    node = tmp_path_factory.mktemp("dev") / "full"
    os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 7))
    return node


@pytest.mark.parametrize("command", FILE_COMMANDS)
def test_a_device_is_never_replaced(tmp_path, capsys, device, command):
    rc, err = run(capsys, *FILE_COMMANDS[command](tmp_path, device))
    assert rc == 2 and "character device" in err, err
    assert stat.S_ISCHR(os.lstat(device).st_mode)
    assert list(tmp_path.iterdir()) == []


@pytest.fixture
def unwritable(tmp_path):
    """A folder this process cannot create files in: a read-only one, or for root a procfs one."""
    if os.geteuid() == 0:
        yield Path("/proc/self")
        return
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    yield folder
    folder.chmod(0o755)


@pytest.mark.parametrize("command", FILE_COMMANDS)
def test_an_unwritable_folder_exits_2_in_one_line(tmp_path, capsys, unwritable, command):
    target = unwritable / "jetshape-out"
    rc, err = run(capsys, *FILE_COMMANDS[command](tmp_path, target))
    assert rc == 2 and err.count("\n") == 1 and err.startswith(f"jetshape: cannot write {target}: "), err
    assert not target.exists()
    assert [p.name for p in tmp_path.iterdir()] in ([], ["ro"])


def test_uplink_writes_neither_file_when_the_limits_cannot_be_written(tmp_path, capsys):
    rc, err = run(capsys, "uplink", SPEC, "-o", tmp_path / "t.bin", *IDS, "--limits-out", tmp_path / "missing" / "l.json")
    assert rc == 2 and "does not exist" in err, err
    assert list(tmp_path.iterdir()) == []


def test_uplink_refuses_one_file_for_both_outputs(tmp_path, capsys):
    rc, err = run(capsys, "uplink", SPEC, "-o", tmp_path / "t.bin", *IDS, "--limits-out", tmp_path / "t.bin")
    assert rc == 2 and "is also the image" in err, err
    assert list(tmp_path.iterdir()) == []


def test_a_late_write_failure_leaves_the_old_files(tmp_path, capsys, monkeypatch):
    """The second of uplink's two files fails after the first is staged: both old files stay."""
    from jetshape.util import atomic

    image, limits = tmp_path / "t.bin", tmp_path / "l.json"
    image.write_bytes(b"old image")
    limits.write_text("old limits")
    real = atomic.tempfile.mkstemp

    def mkstemp(prefix="", suffix="", dir=None):
        if prefix.startswith(".l.json"):
            raise OSError(28, "No space left on device")
        return real(prefix=prefix, suffix=suffix, dir=dir)

    monkeypatch.setattr(atomic.tempfile, "mkstemp", mkstemp)
    rc, err = run(capsys, "uplink", SPEC, "-o", image, *IDS, "--limits-out", limits)
    assert rc == 2 and "No space left on device" in err, err
    assert (image.read_bytes(), limits.read_text()) == (b"old image", "old limits")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["l.json", "t.bin"]


@pytest.mark.parametrize("command", ["solve", "uplink"])
def test_the_input_is_never_overwritten(tmp_path, capsys, command):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC.read_text())
    os.link(spec, tmp_path / "hard.toml")  # the same file under another name
    for target in (spec, tmp_path / "hard.toml"):
        argv = {"solve": ["solve", spec, "-o", target], "uplink": ["uplink", spec, "-o", target, *IDS]}[command]
        rc, err = run(capsys, *argv)
        assert rc == 2 and "never overwrites its input" in err, err
        assert spec.read_text() == SPEC.read_text()


def test_generate_never_overwrites_its_input(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    spec = out / "pc1_table.c"  # a spec named like one of the files it generates
    spec.write_text(SPEC.read_text())
    rc, err = run(capsys, "generate", spec, "-o", out)
    assert rc == 2 and "never overwrites its input" in err, err
    assert [p.name for p in out.iterdir()] == ["pc1_table.c"] and spec.read_text() == SPEC.read_text()


# ------------------------------------------------------------- folder targets


@pytest.mark.parametrize("command", FOLDER_COMMANDS)
def test_bad_folder_target_exits_2_in_one_line_and_writes_nothing(tmp_path, capsys, monkeypatch, device, command):
    monkeypatch.chdir(tmp_path)  # where an empty path would write
    (tmp_path / "afile").write_text("mine")
    for target, words in ((tmp_path / "afile", "not a folder"), (tmp_path / "afile" / "sub", "not a folder"),
                          (device, "character device"), ("", "an empty path")):
        before = tree(tmp_path)
        rc, err = run(capsys, *FOLDER_COMMANDS[command](tmp_path, target))
        assert rc == 2 and err.count("\n") == 1 and words in err, (target, err)
        assert tree(tmp_path) == before
    assert stat.S_ISCHR(os.lstat(device).st_mode)


@pytest.mark.parametrize("command", FOLDER_COMMANDS)
def test_folder_below_an_unwritable_one_exits_2(tmp_path, capsys, unwritable, command):
    target = unwritable / "new" / "out"
    rc, err = run(capsys, *FOLDER_COMMANDS[command](tmp_path, target))
    assert rc == 2 and err.count("\n") == 1 and err.startswith("jetshape: cannot write "), err
    assert not (unwritable / "new").exists()


def test_report_refuses_a_folder_that_is_not_an_earlier_report(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    out = tmp_path / "notes"
    out.mkdir()
    (out / "spec.toml").write_text(SPEC.read_text())
    (out / "notes.txt").write_text("mine")
    before = tree(tmp_path)
    rc, err = run(capsys, "report", SPEC, "-o", out)
    assert rc == 2 and "not an earlier jetshape report" in err, err
    assert tree(tmp_path) == before
    # -o naming the spec itself: a file, not a folder, and never replaced
    rc, err = run(capsys, "report", out / "spec.toml", "-o", out / "spec.toml")
    assert rc == 2 and "not a folder" in err, err
    assert tree(tmp_path) == before


def test_report_replaces_an_earlier_report_but_not_one_holding_its_spec(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    out = tmp_path / "rep"
    out.mkdir()  # an empty folder may be used
    assert run(capsys, "report", SPEC, "-o", out)[0] == 0
    first = tree(out)
    assert ".jetshape-report" in first and "index.html" in first
    (out / "stale.png").write_bytes(b"from an older report")
    assert run(capsys, "report", SPEC, "-o", out)[0] == 0
    assert tree(out) == first  # replaced as a whole: the stale figure is gone
    spec = out / "s.toml"
    spec.write_text(SPEC.read_text())
    rc, err = run(capsys, "report", spec, "-o", out)
    assert rc == 2 and "holds the input" in err, err
    assert spec.read_text() == SPEC.read_text()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


# ---------------------------------------------------- generate owns its folder


def _manifest_files(out: Path) -> set:
    return set(json.loads((out / "manifest.json").read_text())["files"])


def test_generate_removes_what_an_earlier_run_wrote_and_this_one_does_not(tmp_path, capsys):
    out = tmp_path / "gen"
    with_onboard = tmp_path / "onboard.toml"  # paper_case1_robust, its envelope checked on a 6 x 6 grid
    with_onboard.write_text((EXAMPLES / "paper_case1_robust.toml").read_text().replace(
        "[onboard]\n", "[onboard]\nverify_grid = 6\n"))
    assert run(capsys, "generate", with_onboard, "-o", out)[0] == 0
    first = {p.name for p in out.iterdir()}
    resolve = {n for n in first if "_resolve" in n}
    assert resolve and _manifest_files(out) == first - {"manifest.json"}
    (out / "notes.txt").write_text("mine")  # never written by generate: never removed
    changed = sorted(resolve)[0]
    (out / changed).write_text("edited by hand")  # written by generate, changed since: left
    plain = tmp_path / "plain.toml"
    text = with_onboard.read_text()
    plain.write_text(text[: text.index("[onboard]")])
    rc, err = run(capsys, "generate", plain, "-o", out)
    assert rc == 0, err
    now = {p.name for p in out.iterdir()}
    assert now == {"pc1r_table.c", "pc1r_table.h", "pc1r_config.h", "manifest.json", "notes.txt", changed}
    assert _manifest_files(out) == {"pc1r_table.c", "pc1r_table.h", "pc1r_config.h"}
    assert f"left {changed}" in err and "removed " in err


def test_generate_changes_nothing_else_in_its_folder(tmp_path, capsys):
    out = tmp_path / "gen"
    out.mkdir()
    (out / "CMakeLists.txt").write_text("mine")
    (tmp_path / "outside.txt").write_text("mine")
    mine = hashlib.sha256(b"mine").hexdigest()
    # A manifest (planted, or from a hostile spec folder) naming files outside the folder,
    # with their true hashes: only plain names in the folder are generate's to remove.
    listed = {"../outside.txt": mine, str(tmp_path / "outside.txt"): mine, "CMakeLists.txt": "0" * 64}
    (out / "manifest.json").write_text(json.dumps({"schema": "jetshape.manifest/1", "files": listed}))
    assert run(capsys, "generate", SPEC, "-o", out)[0] == 0
    assert {p.name for p in out.iterdir()} == GENERATED | {"CMakeLists.txt"}
    assert (tmp_path / "outside.txt").read_text() == "mine" and (out / "CMakeLists.txt").read_text() == "mine"


def test_generate_refuses_a_device_named_like_its_output(tmp_path, capsys):
    out = tmp_path / "gen"
    out.mkdir()
    os.mkfifo(out / "pc1_config.h")
    rc, err = run(capsys, "generate", SPEC, "-o", out)
    assert rc == 2 and "named pipe" in err, err
    assert [p.name for p in out.iterdir()] == ["pc1_config.h"]


# ------------------------------------------------- standard output, full disks, concurrent runs


def _jetshape(*argv, stdout=None, close_stdout=False):
    """(exit status, stderr) of the command in a new process, its standard output full or closed."""
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-m", "jetshape", *map(str, argv)], stdin=subprocess.DEVNULL, stdout=stdout,
                       stderr=subprocess.PIPE, text=True, timeout=600,
                       preexec_fn=(lambda: os.close(1)) if close_stdout else None)
    return p.returncode, p.stderr


MONTECARLO = ["montecarlo", SPEC, "--samples", "100", "--scheduler", "in-process", "--no-progress", "--no-bound"]


@pytest.mark.parametrize("argv", [["solve", SPEC, "--no-bound"], ["inspect", "--json", "{image}"], MONTECARLO],
                         ids=["solve", "inspect --json", "montecarlo"])
@pytest.mark.parametrize("how", ["/dev/full", "closed"])
def test_standard_output_full_or_closed_exits_2_in_one_line(tmp_path, argv, how):
    uplinked = tmp_path / "t.bin"
    if "{image}" in argv:
        assert cli.main(["uplink", str(SPEC), "-o", str(uplinked), *IDS, "--no-bound"]) == 0
    argv = [str(a).format(image=uplinked) for a in argv]
    if how == "closed":
        rc, err = _jetshape(*argv, close_stdout=True)
        reason = "it is closed"
    else:
        with open("/dev/full", "w") as full:
            rc, err = _jetshape(*argv, stdout=full)
        reason = "No space left on device"
    assert (rc, err) == (2, f"jetshape: cannot write standard output: {reason}\n")


def test_a_full_standard_output_leaves_no_plot(tmp_path):
    plot = tmp_path / "mc.png"
    with open("/dev/full", "w") as full:
        rc, err = _jetshape(*MONTECARLO, "--plot", plot, stdout=full)
    assert rc == 2 and "cannot write standard output" in err, err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("failing", ["mc.json", "mc.png"])
def test_a_full_disk_during_montecarlo_leaves_neither_the_plot_nor_the_result(tmp_path, capsys, monkeypatch, failing):
    """ENOSPC on either file: nothing of the run is left, as if it never ran."""
    from jetshape.util import atomic

    real = atomic.tempfile.mkstemp

    def mkstemp(prefix="", suffix="", dir=None):
        if prefix.startswith(f".{failing}."):
            raise OSError(28, "No space left on device")
        return real(prefix=prefix, suffix=suffix, dir=dir)

    monkeypatch.setattr(atomic.tempfile, "mkstemp", mkstemp)
    rc, err = run(capsys, *MONTECARLO, "-o", tmp_path / "mc.json", "--plot", tmp_path / "mc.png")
    assert rc == 2 and "No space left on device" in err, err
    assert list(tmp_path.iterdir()) == []


def _generated(tag: str, names: list[str]) -> dict:
    """A generate run's files (names holding the run's tag) and the manifest listing them."""
    files = {n: f"{tag} {n}\n".encode() for n in names}
    listed = {n: hashlib.sha256(d).hexdigest() for n, d in files.items()}
    files["manifest.json"] = json.dumps({"schema": "jetshape.manifest/1", "files": listed}).encode()
    return files


def test_two_concurrent_generates_into_one_folder_leave_one_runs_files(tmp_path, monkeypatch):
    """Both runs start from an empty folder and publish at the same time (renames slowed down): the folder
    ends with the files of the run that published last, not a mix of both."""
    import threading
    import time

    from jetshape.emit import codegen

    real = os.replace

    def slow_replace(src, dst):
        time.sleep(0.05)
        real(src, dst)

    monkeypatch.setattr(outputs.os, "replace", slow_replace)
    out = tmp_path / "out"
    out.mkdir()
    runs = {"A": _generated("A", ["a_table.c", "shared.h"]), "B": _generated("B", ["b_table.c", "b_resolve.c", "shared.h"])}
    start = threading.Barrier(2)
    errors = []

    def generate(files):
        start.wait()
        try:
            codegen.write_outputs(out, files)
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=generate, args=(files,)) for files in runs.values()]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    found = {p.name: p.read_bytes() for p in out.iterdir()}
    assert found in list(runs.values()), sorted(found)


def test_concurrent_keygens_into_one_file_exactly_one_succeeds(tmp_path):
    import threading

    from jetshape.image import table

    path = tmp_path / "k.key"
    keys = [table.generate_key(i) for i in range(8)]
    start = threading.Barrier(len(keys))
    won, refused = [], []

    def keygen(key):
        start.wait()
        try:
            table.write_key(path, key)
            won.append(key)
        except FileExistsError:
            refused.append(key)

    threads = [threading.Thread(target=keygen, args=(k,)) for k in keys]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(won) == 1 and len(refused) == len(keys) - 1
    assert table.load_key(path) == won[0]
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
    assert [p.name for p in tmp_path.iterdir()] == ["k.key"]


def test_report_into_a_folder_whose_name_is_not_utf8_works(tmp_path):
    """Under a strict UTF-8 standard output (a UTF-8 locale) the folder's name, byte 0xff in it, is printed as given."""
    import subprocess
    import sys

    folder = os.fsencode(tmp_path) + b"/report\xff"
    p = subprocess.run([os.fsencode(sys.executable), b"-m", b"jetshape", b"report", os.fsencode(SPEC), b"-o", folder],
                       stdin=subprocess.DEVNULL, capture_output=True, timeout=900,
                       env={**os.environ, "PYTHONIOENCODING": "utf-8:strict"})
    assert p.returncode == 0 and b"Traceback" not in p.stderr, p.stderr
    assert p.stdout == b"report written: " + folder + b"/index.html\n"
    assert os.path.isfile(folder + b"/index.html")
