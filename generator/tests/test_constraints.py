"""constraints.txt: one tested combination with Basilisk, inside pyproject.toml's ranges, shipped in the wheel."""
import re
import subprocess
import sys
import tomllib
from pathlib import Path

from jetshape.util import resources

ROOT = Path(__file__).resolve().parents[2]
# bsk 2.12.1's own requirements (its wheel's METADATA): the pins must satisfy them to co-install.
BSK_REQUIRES = {"bsk": "==2.12.1", "matplotlib": ">=3.7.5,<=3.10.9", "numpy": ">=1.24.4,<=2.4.6",
                "tqdm": "==4.67.3", "pillow": ">=10.4.0,<=12.2.0", "pandas": ">=2.0.3,<=3.0.3",
                "protobuf": ">=5.29.4,<=7.35.0", "bokeh": ">=3.1.1,<=3.9.0"}
_REQUIREMENT = re.compile(r"([A-Za-z0-9_.-]+)\s*(.*)")


def _name(text: str) -> str:
    return re.sub(r"[-_.]+", "-", text).lower()


def _version(text: str) -> tuple[int, ...]:
    return tuple(int(p) for p in re.findall(r"\d+", text))


def _satisfies(version: str, specifiers: str) -> bool:
    ops = {">=": lambda a, b: a >= b, "<=": lambda a, b: a <= b, "==": lambda a, b: a == b,
           ">": lambda a, b: a > b, "<": lambda a, b: a < b}
    for spec in filter(None, (s.strip() for s in specifiers.split(","))):
        op = spec[:2] if spec[:2] in ops else spec[:1]
        if not ops[op](_version(version), _version(spec[len(op):])):
            return False
    return True


def _pins() -> dict[str, str]:
    pins = {}
    for line in resources.constraints_file().read_text().splitlines():
        if line and not line.startswith("#"):
            name, version = line.split("==")
            pins[_name(name)] = version
    return pins


def _requirements() -> dict[str, list[str]]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    wanted = {}
    for req in project["dependencies"] + [r for extra in project["optional-dependencies"].values() for r in extra]:
        name, specifiers = _REQUIREMENT.match(req).groups()
        wanted.setdefault(_name(name), []).append(specifiers)
    return wanted


def test_every_dependency_is_pinned_within_its_range():
    pins = _pins()
    for name, ranges in _requirements().items():
        assert name in pins, f"{name} is not pinned in constraints.txt"
        for r in ranges:
            assert _satisfies(pins[name], r), f"{name}=={pins[name]} is outside pyproject.toml's {r}"


def test_the_pins_satisfy_basilisk():
    pins = _pins()
    for name, r in BSK_REQUIRES.items():
        assert _satisfies(pins[name], r), f"{name}=={pins[name]} breaks bsk 2.12.1's {r}"


def test_the_comparison_can_fail():
    assert not _satisfies("3.11.2", ">=3.7.5,<=3.10.9") and not _satisfies("4.70.1", "==4.67.3")
    assert _satisfies("2026.11.0", ">=2024.8") and not _satisfies("13.0.0", "<=12.2.0")


def test_no_dependency_caps_a_date():
    for name, ranges in _requirements().items():
        for r in ranges:
            assert not re.search(r"<=?\s*20\d\d", r), f"{name} {r}: a date cap only expires"


def test_constraints_option_prints_the_shipped_file():
    out = subprocess.run([sys.executable, "-m", "jetshape", "--constraints"], capture_output=True, text=True,
                         check=True)
    path = Path(out.stdout.strip())
    assert path == resources.constraints_file() and path.is_file()
    assert path.read_text() == (ROOT / "constraints.txt").read_text()
