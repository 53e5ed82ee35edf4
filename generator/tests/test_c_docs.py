"""The C API's reference lives in its headers: every public function carries a block, every header its C++ guards.

Public functions are the prototypes of firmware/*.h (those an X-macro declares for each precision too)
and the lowercase function-like macros of the generated headers (templates/*.h.j2, read with their
Jinja tags replaced), such as <prefix>_resolve_solve. The block conventions are docs/c-api.md's
"Reference blocks": a Doxygen comment right above the declaration with @brief, @param[in|out|in,out]
for every named parameter, @retval for every status a status-returning function can give (each a real
member of its enum), @return for any other value, and the paragraphs "Assumptions" and "ISR and
reentrancy".
"""
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FIRMWARE_HEADERS = sorted((ROOT / "firmware").glob("*.h"))
# Not read as templates: jet_constants.h.j2 renders firmware/jet_constants.h (read above), and
# resolve_casadi.h.j2 puts includes around CasADi's header, which writes its own extern "C" guards.
RENDERED_ELSEWHERE = {"jet_constants.h.j2", "resolve_casadi.h.j2"}
TEMPLATE_HEADERS = sorted(p for p in (ROOT / "templates").glob("*.h.j2")
                          if not p.name.startswith("_") and p.name not in RENDERED_ELSEWHERE)
HEADERS = FIRMWARE_HEADERS + TEMPLATE_HEADERS
DIRECTIONS = ("in", "out", "in,out")
SECTIONS = ("@par Assumptions", "@par ISR and reentrancy")
STATUS_NAME = re.compile(r"\bJET_[A-Z]+_(?:OK|E_\w+)\b")


def template_as_c(text):
    """A header template as the C it renders to, near enough to parse: names with a sample prefix."""
    text = re.sub(r"\{#.*?#\}|\{%.*?%\}", "", text, flags=re.S)
    text = text.replace("{{ prefix }}", "pfx").replace("{{ PREFIX }}", "PFX").replace("{{ sfx }}", "d")
    return re.sub(r"\{\{.*?\}\}", "1", text)


def header_text(path):
    text = path.read_text()
    return template_as_c(text) if path.name.endswith(".j2") else text


def split_comments(text):
    """(code with every comment blanked, [(start, end, comment)]). Offsets, newlines and line
    continuations are kept: a comment inside a macro body does not end the macro."""
    comments = [(m.start(), m.end(), m.group()) for m in re.finditer(r"/\*.*?\*/|//[^\n]*", text, re.S)]
    code = list(text)
    for start, end, _ in comments:
        for i in range(start, end):
            if code[i] != "\n" and not (code[i] == "\\" and text[i + 1:i + 2] == "\n"):
                code[i] = " "
    return "".join(code), comments


def directives(code):
    """Each preprocessor directive with its continuation lines: (start, end, logical text)."""
    for m in re.finditer(r"^[ \t]*#(?:[^\n]*\\\n)*[^\n]*", code, re.M):
        yield m.start(), m.end(), re.sub(r"\\\n", " ", m.group())


def declaring_code(code):
    """The code the compiler sees as C declarations: directives blanked except the bodies of macros
    that declare (they hold a ';', as an X-macro declaring a family per precision), C++-only lines
    blanked. Offsets are kept."""
    out = list(code)

    def blank(start, end):
        for i in range(start, end):
            if out[i] != "\n":
                out[i] = " "

    cplusplus = None
    for start, end, text in directives(code):
        if re.match(r"\s*#\s*define\b", text) and ";" in text:
            blank(start, start + len(code[start:end].split("\n")[0]))
            for i in range(start, end):
                if out[i] == "\\":
                    out[i] = " "
        else:
            blank(start, end)
        if re.match(r"\s*#\s*ifdef\s+__cplusplus\b", text):
            cplusplus = end
        elif cplusplus is not None and re.match(r"\s*#\s*endif", text):
            blank(cplusplus, start)
            cplusplus = None
    return "".join(out)


def statements(code):
    """(start, text) of every file-scope statement ending in ';' (braces' insides skipped)."""
    depth, start = 0, 0
    for i, ch in enumerate(code):
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        elif ch == ";" and depth == 0:
            text = code[start:i]
            first = len(text) - len(text.lstrip())
            yield start + first, text.strip()
            start = i + 1


PROTOTYPE = re.compile(r"(?P<ret>[A-Za-z_][\w\s*]*?[\s*])(?P<name>[A-Za-z_][\w#]*)\s*\((?P<params>[^()]*)\)", re.S)


def param_names(params):
    names = []
    for p in params.split(","):
        p = re.sub(r"\[[^\]]*\]", "", p).strip()
        if p and p != "void":
            names.append(re.search(r"(\w+)$", p).group(1))
    return names


def block_before(text, comments, at):
    """The comment on lines of its own that ends right above offset `at` (only blanks and line
    continuations between): not the trailing comment of a line of code before it."""
    for start, end, comment in reversed(comments):
        if end <= at:
            own_line = not text[text.rfind("\n", 0, start) + 1:start].strip()
            return comment if own_line and re.fullmatch(r"[\s\\]*", text[end:at]) else None
    return None


def declarations(text):
    """Every public function of a header: dict(name, ret (None for a macro), params, block, calls)."""
    code, comments = split_comments(text)
    found = []
    for at, stmt in statements(declaring_code(code)):
        m = PROTOTYPE.fullmatch(stmt)
        if m and not stmt.startswith(("typedef", "extern")):
            found.append(dict(name=m["name"], ret=" ".join(m["ret"].split()), params=param_names(m["params"]),
                              block=block_before(text, comments, at), calls=None))
    for start, _, logical in directives(code):
        m = re.match(r"\s*#\s*define\s+(\w*[a-z]\w*)\(([^)]*)\)\s*(.*)", logical, re.S)
        if m:
            call = re.match(r"\(*\s*(\w+)\s*\(", m[3])
            found.append(dict(name=m[1], ret=None, params=param_names(m[2]), block=block_before(text, comments, start),
                              calls=call[1] if call else None))
    return found


def status_members(texts):
    """Members of every status enum of the headers, by type name; X-macro lists expanded."""
    lists, entry_prefix = {}, {}
    for text in texts:
        code, _ = split_comments(text)
        for _, _, logical in directives(code):
            if m := re.match(r"\s*#\s*define\s+(\w+_STATUS_LIST)\(X\)(.*)", logical, re.S):
                lists[m[1]] = re.findall(r"X\((\w+)\)", m[2])
            elif m := re.match(r"\s*#\s*define\s+(\w+)\(name\)\s+(\w+)##name\s*,", logical):
                entry_prefix[m[1]] = m[2]
    members = {}
    for text in texts:
        code, _ = split_comments(text)
        for m in re.finditer(r"typedef\s+enum\s*\{([^}]*)\}\s*(\w+_status_t)\s*;", code):
            names = []
            for item in m[1].split(","):
                if x := re.match(r"\s*(\w+_STATUS_LIST)\((\w+)\)", item):
                    names += [entry_prefix[x[2]] + n for n in lists[x[1]]]
                    item = item[x.end():]
                if n := re.match(r"\s*(\w+)", item):
                    names.append(n[1])
            members[m[2]] = [n for n in names if not n.endswith("_STATUS_COUNT")]
    return members


def problems(decl, members, return_of):
    """What the block of one declaration lacks or gets wrong, as readable lines."""
    name, block = decl["name"].replace("##", ""), decl["block"]
    if block is None or not block.startswith("/**"):
        return [f"{name}: no /** reference block right above it"]
    out = []
    if "@brief" not in block:
        out.append(f"{name}: no @brief")
    documented = re.findall(r"@param\[([^\]]*)\]\s+(\w+)", block)
    for p in decl["params"]:
        dirs = [d for d, n in documented if n == p]
        if not dirs:
            out.append(f"{name}: no @param[in|out|in,out] {p}")
        elif dirs[0] not in DIRECTIONS:
            out.append(f"{name}: @param {p} has direction [{dirs[0]}], not one of {DIRECTIONS}")
    out += [f"{name}: @param {n} names no parameter" for _, n in documented if n not in decl["params"]]
    if len(re.findall(r"@param\b", block)) != len(documented):
        out.append(f"{name}: a @param without [direction]")
    ret = decl["ret"] if decl["calls"] is None else return_of(decl["calls"])
    retvals = [r for names in re.findall(r"@retval\s+(\w+(?:,[\s*\\]*\w+)*)", block)
               for r in re.split(r",[\s*\\]*", names)]
    if ret is not None and ret in members:
        if not retvals:
            out.append(f"{name}: returns {ret} but has no @retval")
        out += [f"{name}: @retval {r} is not a {ret}" for r in retvals if r not in members[ret]]
        if members[ret][0] not in retvals:
            out.append(f"{name}: no @retval {members[ret][0]}")
    elif retvals:
        out.append(f"{name}: @retval on a function that returns no status")
    elif ret not in (None, "void") and "@return" not in block:
        out.append(f"{name}: returns {ret} but has no @return")
    out += [f"{name}: no '{s}' paragraph" for s in SECTIONS if s not in block]
    known = {n for ms in members.values() for n in ms}
    out += [f"{name}: names {n}, which no status enum has" for n in sorted(set(STATUS_NAME.findall(block)) - known)]
    return out


@pytest.fixture(scope="module")
def api():
    """(declarations by header, status members by enum, return type of any runtime function)."""
    texts = {p: header_text(p) for p in HEADERS}
    decls = {p: declarations(t) for p, t in texts.items()}
    prototypes = [d for ds in decls.values() for d in ds if d["ret"] is not None]

    def return_of(called):
        for d in prototypes:
            if re.fullmatch(d["name"].replace("##S", r"\w+"), called):
                return d["ret"]
        raise AssertionError(f"a generated macro calls {called}, which no runtime header declares")

    return decls, status_members(texts.values()), return_of


@pytest.mark.parametrize("header", HEADERS, ids=lambda p: p.name)
def test_every_public_function_has_a_complete_reference_block(api, header):
    decls, members, return_of = api
    found = [line for d in decls[header] for line in problems(d, members, return_of)]
    assert not found, f"{header.relative_to(ROOT)}:\n  " + "\n  ".join(found)


def test_the_parser_sees_every_kind_of_public_function(api):
    """The check above passes vacuously if the parser finds nothing: it must find plain prototypes,
    the re-solver's family declared once per precision, and the generated header's call macros."""
    decls, members, _ = api
    names = {d["name"] for ds in decls.values() for d in ds}
    assert {"jet_scheduler_tick", "jet_table_stage", "jet_lu_factor", "jet_crc32_init"} <= names
    assert {"jet_onboard_solve_##S", "jet_onboard_stage_##S"} <= names
    assert {"pfx_resolve_solve", "pfx_resolve_ticks", "pfx_resolve_quantize", "pfx_resolve_image",
            "pfx_resolve_stage"} <= names
    solve = next(d for d in decls[ROOT / "firmware" / "jet_onboard.h"] if d["name"] == "jet_onboard_solve_##S")
    assert solve["params"] == ["model", "freq_scale", "disp_scale", "work", "out"]
    assert {"JET_TABLE_E_NO_ACTIVE", "JET_RESOLVE_E_SIZE", "JET_SCHED_E_NOT_GRANTED"} <= {
        n for ms in members.values() for n in ms}
    assert "JET_TABLE_STATUS_COUNT" not in members["jet_table_status_t"]


SAMPLE_ENUM = "typedef enum { S_OK = 0, S_E_NULL } s_status_t;\n"
GOOD_BLOCK = """/**
 * @brief Do it.
 * @param[in] a   A thing; not NULL.
 * @param[out] b  Its result.
 * @retval S_OK      done.
 * @retval S_E_NULL  a or b NULL.
 * @par Assumptions
 *     None.
 * @par ISR and reentrancy
 *     ISR-safe: yes.
 */
"""


def sample_problems(block, prototype="s_status_t s_do(const int *a, int *b);\n"):
    text = SAMPLE_ENUM + block + prototype
    [decl] = declarations(text)
    return problems(decl, status_members([text]), lambda called: None)


@pytest.mark.parametrize("edit, expected", [
    (lambda b: b, []),
    (lambda b: b.replace("/**", "/*"), ["s_do: no /** reference block right above it"]),
    (lambda b: b.replace(" * @param[out] b  Its result.\n", ""), ["s_do: no @param[in|out|in,out] b"]),
    (lambda b: b.replace("@param[out] b", "@param[inout] b"),
     ["s_do: @param b has direction [inout], not one of ('in', 'out', 'in,out')"]),
    (lambda b: b.replace("@param[out] b", "@param[out] c"),
     ["s_do: no @param[in|out|in,out] b", "s_do: @param c names no parameter"]),
    (lambda b: b.replace("@retval S_E_NULL", "@retval S_E_BUSY"), ["s_do: @retval S_E_BUSY is not a s_status_t"]),
    (lambda b: re.sub(r" \* @retval.*\n", "", b), ["s_do: returns s_status_t but has no @retval",
                                                  "s_do: no @retval S_OK"]),
    (lambda b: b.replace("@par ISR and reentrancy", "ISR:"), ["s_do: no '@par ISR and reentrancy' paragraph"]),
])
def test_the_check_refuses_an_incomplete_block(edit, expected):
    assert sample_problems(edit(GOOD_BLOCK)) == expected


def test_the_check_takes_a_block_only_when_it_is_right_above():
    assert sample_problems(GOOD_BLOCK + "int unrelated;\n") == ["s_do: no /** reference block right above it"]


@pytest.mark.parametrize("header", HEADERS, ids=lambda p: p.name)
def test_every_header_has_extern_c_guards(header):
    code, _ = split_comments(header_text(header))
    opening = re.search(r'#ifdef __cplusplus\s*\n\s*extern "C" \{\s*\n\s*#endif', code)
    closing = re.search(r"#ifdef __cplusplus\s*\n\s*\}\s*\n\s*#endif", code)
    assert opening and closing and opening.end() < closing.start(), f"{header.name}: no extern \"C\" guards"
    starts = [at for at, _ in statements(declaring_code(code))]
    assert all(opening.end() <= at <= closing.start() for at in starts), (
        f"{header.name}: a declaration outside its extern \"C\" guards")
