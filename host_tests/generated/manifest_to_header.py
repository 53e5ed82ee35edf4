"""Turn a jetshape manifest.json into expected.h for test_generated.c.

The header carries what the generator *predicted* (edges, final modal state,
residual vibration) and the plant's modal data, read from the manifest rather
than from the generated table, so the test compares two independent paths:
the rendered C table run through the scheduler, and the manifest's numbers.

Standard library only: it runs with whatever Python CMake was given.
usage: python manifest_to_header.py MANIFEST.json OUT.h
"""
from __future__ import annotations

import json
import os
import sys
import tempfile


def c_double(x: float) -> str:
    text = repr(float(x))
    return text if any(c in text for c in ".en") else text + ".0"


def doubles(values) -> str:
    # C forbids empty initialisers and zero-length arrays: pad with one 0.0
    # (the count macros say how many entries are real).
    return ", ".join(c_double(v) for v in values) if values else "0.0"


def header(m: dict) -> str:
    plant, final = m["plant"], m["predicted"]["final_state"]
    prefix = m["prefix"]
    n_inputs, n_flex = len(plant["rigid_gain"]), len(plant["omega"])
    jets = {j["side"]: j["input"] for j in m["jets"]}
    after = m["predicted"]["after_quantization"]
    edges = ",\n".join(f"    {{ {e['tick']}u, 0x{e['mask']:08X}u }}" for e in m["edges"])
    flex_gain = ", ".join("{ " + doubles(row) + " }" for row in plant["flex_gain"]) or "{ 0.0 }"
    lines = [
        f"/* {m['banner']} */",
        "/* expected.h - written by host_tests/generated/manifest_to_header.py from manifest.json. */",
        "#ifndef EXPECTED_H",
        "#define EXPECTED_H",
        "",
        f'#include "{prefix}_table.h"',
        f'#include "{prefix}_config.h"',
        "",
        "/* The generated symbols under fixed names, so one test source serves every spec. */",
        f"#define EXP_TABLE {prefix}_edges",
        f"#define EXP_TABLE_COUNT {prefix.upper()}_EDGE_COUNT",
        f"#define EXP_CONFIG_TICK_RATE_HZ {prefix.upper()}_TICK_RATE_HZ",
        f"#define EXP_CONFIG_POSITIVE_MASK {prefix.upper()}_JETS_POSITIVE_MASK",
        f"#define EXP_CONFIG_NEGATIVE_MASK {prefix.upper()}_JETS_NEGATIVE_MASK",
        "",
        "/* From the manifest. */",
        f"#define EXP_TICK_RATE_HZ {m['tick_rate']}u",
        f"#define EXP_EDGE_COUNT {len(m['edges'])}u",
        f"#define EXP_DURATION_TICKS {m['duration_ticks']}u",
        f"#define EXP_POSITIVE_MASK 0x{m['side_masks']['positive']:08X}u",
        f"#define EXP_NEGATIVE_MASK 0x{m['side_masks']['negative']:08X}u",
        "/* 1: both sides push one input in opposite directions (never open together). */",
        f"#define EXP_OPPOSITE {1 if jets[1] == jets[-1] else 0}",
        f"#define EXP_POSITIVE_INPUT {jets[1]}u",
        f"#define EXP_NEGATIVE_INPUT {jets[-1]}u",
        f"#define EXP_OPEN_DELAY {c_double(m['timing']['open_delay'])}",
        f"#define EXP_CLOSE_DELAY {c_double(m['timing']['close_delay'])}",
        f"#define EXP_N_INPUTS {n_inputs}u",
        f"#define EXP_N_FLEX {n_flex}u",
        f"#define EXP_RIGID_TARGET {c_double(plant['rigid_target'])}",
        f"#define EXP_SOLUTION_TF {c_double(m['solution']['tf'])}",
        f"#define EXP_T_END {c_double(final['t'])}",
        f"#define EXP_RIGID_POSITION {c_double(final['rigid_position'])}",
        f"#define EXP_RIGID_VELOCITY {c_double(final['rigid_velocity'])}",
        f"/* Relative to the move: {after['position_error']!r} (position), vibration {after['vibration']!r}. */",
        "",
        f"static const jet_edge_t exp_edges[EXP_EDGE_COUNT] = {{\n{edges}\n}};",
        f"static const double exp_rigid_gain[EXP_N_INPUTS] = {{ {doubles(plant['rigid_gain'])} }};",
        f"static const double exp_omega[{max(n_flex, 1)}] = {{ {doubles(plant['omega'])} }};",
        f"static const double exp_zeta[{max(n_flex, 1)}] = {{ {doubles(plant['zeta'])} }};",
        f"static const double exp_flex_gain[{max(n_flex, 1)}][EXP_N_INPUTS] = {{ {flex_gain} }};",
        f"static const double exp_y[{max(n_flex, 1)}] = {{ {doubles(final['y'])} }};",
        f"static const double exp_y_dot[{max(n_flex, 1)}] = {{ {doubles(final['y_dot'])} }};",
        f"static const double exp_amplitude[{max(n_flex, 1)}] = {{ {doubles(final['residual_amplitude'])} }};",
        "",
        "#endif /* EXPECTED_H */",
        "",
    ]
    return "\n".join(lines)


def main(argv) -> int:
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    with open(argv[1], encoding="utf-8") as f:
        text = header(json.load(f))
    out_dir = os.path.dirname(os.path.abspath(argv[2]))
    fd, tmp = tempfile.mkstemp(dir=out_dir, suffix=".tmp")
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
