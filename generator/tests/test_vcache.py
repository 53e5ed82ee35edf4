"""The verification cache (vcache.py): keyed by everything the envelope check depends on, an entry
that is not sound never trusted, and `generate` writes the same bytes with and without it."""
import json
import shutil

import pytest

from jetshape import cli
from jetshape.onboard import envelope, flash, vcache
from jetshape.util import resources
from jetshape.model import spec as spec_mod

from conftest import EXAMPLES

SPEC = EXAMPLES / "paper_case1_robust.toml"


class _Solution:
    """What the key reads of a solution: its JSON."""

    def __init__(self, text="{}"):
        self.text = text

    def to_json(self):
        return self.text


def _verification(cells=2, shrunk=False):
    declared = envelope.Box(((0.8, 1.25),), (0.5, 2.0))
    verified = envelope.Box(((0.9, 1.1),), (0.5, 1.0)) if shrunk else declared
    points = (envelope.Point((0.8, 0.5), (0, 0)), envelope.Point((1.0123456789012345, 1.7), None))
    outcomes = tuple(envelope.Outcome(p, "OK", 3, 1, 0, 1.25e-13 * (k + 1), "") for k, p in enumerate(points))
    footprint = flash.Footprint(640, (1200, 96), 300, 200, 4, "arm-none-eabi-gcc -mcpu=cortex-m4 -Os")
    return envelope.Verification(declared, verified, "double", 3, cells, 1, outcomes, 4 if shrunk else 0, 4,
                                 footprint, 0 if shrunk else 4096)


RESOLVER = {"pc1r_resolve.c": b"/* c */\n", "pc1r_resolve.h": bytes(range(256))}


def test_an_entry_gives_back_what_was_stored_and_the_spec_it_was_chosen_for(tmp_path):
    spec = spec_mod.load(SPEC)
    cache = vcache.Cache(tmp_path / "c")
    for shrunk in (False, True):
        v = _verification(cells=4, shrunk=shrunk)
        cache.store("k", v, RESOLVER)
        got, chosen, resolver = cache.load("k", spec)
        assert got == v and resolver == RESOLVER
        assert chosen.onboard.cells == 4
        assert envelope.declared(chosen.onboard) == (v.verified if shrunk else envelope.declared(spec.onboard))


def _corruptions(path):
    text = path.read_text()
    yield "truncated", text[: len(text) // 2]
    yield "not JSON", "\0\1\2"
    yield "a list", "[]"
    other = json.loads(text)
    other["key"] = "another"
    yield "another key", json.dumps(other)
    other = json.loads(text)
    other["schema"] = "jetshape.vcache/0"
    yield "another schema", json.dumps(other)
    tampered = json.loads(text)
    tampered["payload"]["verification"]["fields"]["cells"] = 1
    yield "payload changed, checksum not", json.dumps(tampered)
    foreign = json.loads(text)
    foreign["payload"]["verification"] = {"type": "Path", "fields": {}}
    foreign["checksum"] = vcache._checksum(foreign["payload"])
    yield "a type no entry holds", json.dumps(foreign)


def test_a_corrupt_truncated_or_foreign_entry_is_ignored(tmp_path):
    spec = spec_mod.load(SPEC)
    cache = vcache.Cache(tmp_path)
    cache.store("k", _verification(), RESOLVER)
    good = cache.path("k").read_text()
    for what, text in list(_corruptions(cache.path("k"))):
        cache.path("k").write_text(text)
        assert cache.load("k", spec) is None, what
    cache.path("k").write_text(good)
    shutil.copy(cache.path("k"), cache.path("k2"))  # an entry under another name holds another key
    assert cache.load("k2", spec) is None and cache.load("k", spec) is not None
    cache.path("k").unlink()
    cache.path("k").mkdir()
    assert cache.load("k", spec) is None and cache.load("absent", spec) is None


def test_the_key_is_the_content_and_everything_the_check_depends_on(tmp_path, monkeypatch):
    spec = spec_mod.load(SPEC)
    copy = tmp_path / "elsewhere.toml"
    copy.write_text("# another path, a comment\n" + SPEC.read_text())
    base = vcache.key(spec, _Solution(), False, None)
    assert vcache.key(spec_mod.load(copy), _Solution(), False, None) == base
    changed = tmp_path / "changed.toml"
    changed.write_text(SPEC.read_text().replace("max_iterations = 20", "max_iterations = 19"))
    others = {
        "spec": vcache.key(spec_mod.load(changed), _Solution(), False, None),
        "solution": vcache.key(spec, _Solution('{"tf": 1}'), False, None),
        "shrink": vcache.key(spec, _Solution(), True, None),
        "bound": vcache.key(spec, _Solution(), False, False),
    }
    code = tmp_path / "code.py"
    code.write_text("x = 1\n")
    inputs = resources.generator_inputs()
    monkeypatch.setattr(resources, "generator_inputs", lambda: inputs + [code])
    with_code = vcache.key(spec, _Solution(), False, None)
    code.write_text("x = 2\n")  # an editable checkout's change: same version, other bytes
    others["code"] = vcache.key(spec, _Solution(), False, None)
    assert with_code != base
    fake_cc = tmp_path / "cc"
    fake_cc.write_text("#!/bin/sh\necho 'another compiler 1.0'\n")
    fake_cc.chmod(0o755)
    monkeypatch.setenv("CC", str(fake_cc))
    others["compiler"] = vcache.key(spec, _Solution(), False, None)
    keys = [base, with_code, *others.values()]
    assert len(set(keys)) == len(keys), others


def test_the_key_reads_every_module_of_every_stage_package():
    """A change to any module, in whichever stage package, changes what the envelope check would find."""
    package = resources.package_dir()
    modules = {p for p in package.rglob("*.py") if "__pycache__" not in p.parts}
    assert package / "solver" / "solve.py" in modules
    assert modules <= set(resources.generator_inputs())


def test_the_default_folder_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv("JETSHAPE_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert vcache.default_dir() == tmp_path / "xdg" / "jetshape"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert vcache.default_dir() == tmp_path / "home" / ".cache" / "jetshape"
    monkeypatch.setenv("JETSHAPE_CACHE_DIR", str(tmp_path / "mine"))
    assert vcache.default_dir() == tmp_path / "mine"


def test_a_cache_dir_that_is_a_file_exits_2_naming_the_option(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    assert cli.main(["generate", str(SPEC), "-o", str(tmp_path / "out"), "--cache-dir", str(tmp_path / "file")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--cache-dir" in err and "not a folder" in err
    assert not (tmp_path / "out").exists()


def _small(tmp_path):
    spec = tmp_path / "small.toml"
    spec.write_text(SPEC.read_text().replace("[onboard]\n", "[onboard]\nverify_grid = 2\nverify_random = 1\n"))
    return spec


def _read(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.mark.numerical
def test_generate_writes_the_same_bytes_from_the_cache_and_shows_its_stages(tmp_path, capsys, monkeypatch):
    spec, cache = _small(tmp_path), tmp_path / "cache"
    run = ["generate", str(spec), "--no-bound", "--cache-dir", str(cache)]
    assert cli.main([*run, "-o", str(tmp_path / "a"), "--progress"]) == 0
    out, err = capsys.readouterr()
    assert out == "" and "jetshape: verification: verified" in err
    line = err.split("\n")[0]  # the status line, redrawn after carriage returns
    assert "\r" in line and all(s in line for s in ("solve", "start table", "verify", "points verified", "starts"))
    assert len(list(cache.iterdir())) == 1

    def no_check(*args, **kwargs):
        raise AssertionError("the envelope was checked again")

    with monkeypatch.context() as m:
        m.setattr(envelope, "check", no_check)
        assert cli.main([*run, "-o", str(tmp_path / "b")]) == 0
    err = capsys.readouterr().err
    assert "jetshape: verification: cached" in err and "\r" not in err
    assert cli.main(["generate", str(spec), "--no-bound", "--no-cache", "-o", str(tmp_path / "c")]) == 0
    assert "verification:" not in capsys.readouterr().err
    assert _read(tmp_path / "a") == _read(tmp_path / "b") == _read(tmp_path / "c")

    entry = next(cache.iterdir())
    entry.write_bytes(entry.read_bytes()[:-100])  # truncated: checked again, and replaced
    assert cli.main([*run, "-o", str(tmp_path / "d")]) == 0
    assert "jetshape: verification: verified" in capsys.readouterr().err
    assert _read(tmp_path / "d") == _read(tmp_path / "a")
    assert vcache.Cache(cache).load(entry.stem, spec_mod.load(spec)) is not None


def test_with_a_log_each_lookup_and_each_kept_check_is_one_line(tmp_path, monkeypatch):
    spec, cache, log = spec_mod.load(SPEC), vcache.Cache(tmp_path / "c"), tmp_path / "log"
    monkeypatch.setenv(vcache.LOG_VAR, str(log))
    assert cache.lookup(spec, _Solution(), False, None) is None
    cache.keep(_verification(), RESOLVER)
    assert cache.lookup(spec, _Solution(), False, None) is not None
    name = vcache.key(spec, _Solution(), False, None)
    lines = [line.split(" ") for line in log.read_text().splitlines()]
    assert [line[0] for line in lines] == ["miss", "verified", "cached"]
    assert all(line[1:4] == [name[:16], "pc1r", "double"] for line in lines)
    assert float(lines[1][4].removesuffix("s")) >= 0.0 and len(lines[0]) == len(lines[2]) == 4
