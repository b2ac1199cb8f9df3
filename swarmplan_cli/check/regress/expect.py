"""The ``expect`` block of a scenario file: comparing a result with it, and rewriting it in place.

- ``expect.solved``, when given, must equal the plan's ``solved`` exactly;
- each ``expect.arrival[robot]`` must be within ``expect.tolerance``
  (relative to the expected value) of the robot's arrival time.

``--update`` rewrites the block textually: every other byte of the file, comments included, is kept.
"""

from __future__ import annotations

import difflib
import hashlib
import math
import re
import warnings
from decimal import Decimal
from pathlib import Path
from typing import Callable

import yaml

from ...scenario import ScenarioError, load_scenario, parse_scenario
from ...util import write_bytes_atomic
from .results import ScenarioResult, _display, _num, _one_line, _yes

__all__ = ["DEFAULT_TOLERANCE", "UNSOLVED_NO_EXPECT", "expect_block", "rewrite_expect"]

#: Tolerance written by ``--update`` when a file has none.
DEFAULT_TOLERANCE = 0.05
#: Absolute slack (s) on arrival comparisons: half the unit of the two
#: decimals ``--update`` writes, so a freshly written value always matches.
ARRIVAL_SLACK = 0.005

# YAML line breaks as PyYAML counts them (marks' line numbers follow these).
_LINE = re.compile(r"[^\r\n\x85\u2028\u2029]*(?:\r\n|[\r\n\x85\u2028\u2029]|$)")
# A top-level expect key at the start of a line.
_EXPECT_KEY = re.compile(r"""\ufeff?(?:expect|"expect"|'expect')[ \t]*:""")
# Plain names YAML would not read back as text.
_YAML_WORDS = {"y", "n", "yes", "no", "on", "off", "true", "false", "null"}


# --------------------------------------------------------------------------
# Comparing a result with the expect block
# --------------------------------------------------------------------------


def _arrival_ok(actual: float | None, expected: float, tolerance: float) -> bool:
    if actual is None or not math.isfinite(actual):
        return False
    return abs(actual - expected) <= tolerance * abs(expected) + ARRIVAL_SLACK


UNSOLVED_NO_EXPECT = ("unsolved (no expectation): the file has no expect block; add one (`swarmplan check"
                      " --update` writes it, with solved: false) or pass --allow-unsolved")
"""The failure of a scenario that has no ``expect`` block and is not solved (``--allow-unsolved`` drops it)."""


def _compare(result: ScenarioResult, expect) -> None:
    """Fill ``failures`` and ``summary`` from the expectations.

    Without an ``expect`` block, an unsolved plan is a failure (:data:`UNSOLVED_NO_EXPECT`).
    """
    parts = []
    if expect is None:
        if result.solved is False:
            parts.append("unsolved (no expectation)")
            result.failures.append(UNSOLVED_NO_EXPECT)
        else:
            parts.append("no expect")
    else:
        if expect.solved is not None:
            parts.append(f"solved {_yes(expect.solved)} vs {_yes(result.solved)}")
            if expect.solved != result.solved:
                result.failures.append(
                    f"solved: expected {_yes(expect.solved)}, got {_yes(result.solved)}"
                )
        arrivals = list(expect.arrival.items())
        good = 0
        for robot, wanted in arrivals:
            got = result.arrival.get(robot)
            if _arrival_ok(got, wanted, expect.tolerance):
                good += 1
            else:
                shown = "not solved" if got is None else f"{got:.2f}"
                off = ""
                if got is not None and wanted:
                    off = f", {100 * (got - wanted) / wanted:+.1f}%"
                result.failures.append(
                    f"arrival {robot}: expected {wanted:.2f} ±{100 * expect.tolerance:g}%, got {shown}{off}"
                )
        if len(arrivals) <= 2:
            parts += [f"{robot} {wanted:.2f} vs {_num(result.arrival.get(robot))}" for robot, wanted in arrivals]
        elif arrivals:
            parts.append(f"{good}/{len(arrivals)} arrivals ok")
        if not parts:
            parts.append("expect: nothing")
    if result.failures:
        result.kind = "expect"
    result.summary = ", ".join(parts)


# --------------------------------------------------------------------------
# Rewriting the expect block
# --------------------------------------------------------------------------


def _yaml_float(value: float) -> str:
    """A float as YAML 1.1 reads it back exactly (always with a dot, never an exponent)."""
    text = repr(float(value))
    if "e" in text or "E" in text:
        text = format(Decimal(text), "f")
    if "." not in text:
        text += ".0"
    return text


def _yaml_key(name: str) -> str:
    if re.fullmatch(r"[a-z][a-z0-9_-]*", name) and name not in _YAML_WORDS:
        return name
    return '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'


def expect_block(solved: bool, arrival: dict, tolerance: float, *, indent: str = "  ", newline: str = "\n",
                 comments: dict | None = None) -> str:
    """The text of a top-level ``expect`` block.

    Parameters
    ----------
    solved : bool
        Value of ``expect.solved``.
    arrival : dict
        Arrival time (s) per robot name; written as given (round first).
    tolerance : float
        Value of ``expect.tolerance``.
    indent : str, optional
        Indentation of the keys under ``expect``.
    newline : str, optional
        Line ending.
    comments : dict, optional
        Trailing comments (with their leading spaces) to keep, by key:
        ``"expect"``, ``"solved"``, ``"arrival"``, ``"tolerance"``.

    Returns
    -------
    str
        The block, every line ended by ``newline``.
    """
    notes = comments or {}
    entries = [f"{_yaml_key(k)}: {_yaml_float(v)}" for k, v in arrival.items()]
    flow = "{" + ", ".join(entries) + "}"
    lines = [
        f"expect:{notes.get('expect', '')}",
        f"{indent}solved: {'true' if solved else 'false'}{notes.get('solved', '')}",
    ]
    if len(flow) + len(indent) + 9 <= 100:
        lines.append(f"{indent}arrival: {flow}{notes.get('arrival', '')}")
    else:
        lines.append(f"{indent}arrival:{notes.get('arrival', '')}")
        lines += [f"{indent}{indent}{entry}" for entry in entries]
    lines.append(f"{indent}tolerance: {_yaml_float(tolerance)}{notes.get('tolerance', '')}")
    return "".join(line + newline for line in lines)


def _lines(text: str) -> list[str]:
    """Lines with their endings, split where YAML breaks lines; they join back to ``text``."""
    out = [m.group() for m in _LINE.finditer(text)]
    if out and out[-1] == "":
        out.pop()
    return out


def _comment(line: str) -> str:
    """A trailing ``  # ...`` comment of a one-line entry without quotes, or ''."""
    body = line.rstrip("\r\n\x85\u2028\u2029")
    if "'" in body or '"' in body:
        return ""
    m = re.search(r"[ \t]+#.*$", body)
    return m.group() if m else ""


def _last_line(node) -> int:
    """0-based line of the last character of a node's content (comments excluded)."""
    if isinstance(node, yaml.ScalarNode) or getattr(node, "flow_style", False):
        mark = node.end_mark
        return mark.line if mark.column > 0 or mark.line == node.start_mark.line else mark.line - 1
    children = node.value if isinstance(node, yaml.SequenceNode) else [n for pair in node.value for n in pair]
    return max([node.start_mark.line] + [_last_line(c) for c in children])


def _top_level_keys(text: str) -> list[tuple[str, int, int]]:
    """Top-level keys of a block mapping document: name, key line and last line of the value (0-based)."""
    node = yaml.compose(text.lstrip("\ufeff"), Loader=yaml.SafeLoader)
    if not isinstance(node, yaml.MappingNode) or node.flow_style:
        raise ValueError("the top level is not a block mapping")
    return [(k.value, k.start_mark.line, _last_line(v)) for k, v in node.value if isinstance(k, yaml.ScalarNode)]


def rewrite_expect(text: str, solved: bool, arrival: dict, tolerance: float) -> str:
    """Replace (or add) the top-level ``expect`` block of a scenario's text.

    The block is the ``expect:`` key line and the lines after it that are
    indented or blank, up to the next line that starts in the first column
    (the next top-level key, or a comment there) or the end of the file;
    blank lines at its end stay where they are. Every byte outside it is
    kept. Trailing comments of the ``expect:`` line and of one-line
    ``solved``, ``arrival`` and ``tolerance`` entries are carried over, as
    are the block's indentation and the file's line endings. Without a
    block, one is appended at the end of the file.

    Parameters
    ----------
    text : str
        The scenario file's text (a block mapping at the top level).
    solved : bool
        New ``expect.solved``.
    arrival : dict
        New ``expect.arrival`` (robot name to seconds), written as given.
    tolerance : float
        New ``expect.tolerance``.

    Returns
    -------
    str
        The new text.

    Raises
    ------
    ValueError
        When the top level is not a block mapping, or its ``expect`` key
        does not start a line.
    """
    lines = _lines(text)
    first_end = re.search(r"\r\n|[\r\n\x85\u2028\u2029]", text)
    newline = first_end.group() if first_end and first_end.group() in ("\n", "\r\n", "\r") else "\n"
    keys = _top_level_keys(text)
    where = [(line, last) for key, line, last in keys if key == "expect"]
    if not where:
        tail = "" if not text or text.endswith(("\n", "\r")) else newline
        return text + tail + expect_block(solved, arrival, tolerance, newline=newline)
    start, end = _block_lines(lines, keys, *where[0])
    old = lines[start:end]
    notes, indent = _kept_layout(old)
    prefix = "\ufeff" if old[0].startswith("\ufeff") else ""
    block = prefix + expect_block(solved, arrival, tolerance, indent=indent, newline=newline, comments=notes)
    if not old[-1].endswith(("\n", "\r", "\x85", "\u2028", "\u2029")):
        block = block[: -len(newline)]  # the file ended without a line break; so does the new one
    return "".join(lines[:start]) + block + "".join(lines[end:])


def _block_lines(lines: list[str], keys: list, start: int, last: int) -> tuple[int, int]:
    """``[start, end)``: the lines of the expect block whose key is on line ``start`` and value ends on ``last``."""
    if start >= len(lines) or not _EXPECT_KEY.match(lines[start]):
        raise ValueError(f"line {start + 1}: the expect key does not start the line")
    end = max(start, last) + 1
    while end < len(lines) and (lines[end][:1] in (" ", "\t") or not lines[end].strip()):
        end += 1
    while end > max(start, last) + 1 and not lines[end - 1].strip():
        end -= 1
    later = [line for _key, line, _last in keys if line > start]
    if later and min(later) < end:
        raise ValueError(f"line {start + 1}: cannot tell where the expect block ends")
    return start, end


def _kept_layout(old: list[str]) -> tuple[dict, str]:
    """The trailing comments (by key) and the indentation of the old block's lines, to carry over."""
    notes = {}
    head = _EXPECT_KEY.match(old[0])
    if re.fullmatch(r"[ \t]*(#.*)?", old[0][head.end():].rstrip("\r\n\x85\u2028\u2029")):
        notes["expect"] = _comment(old[0])
    indents = [m.group(1) for m in (re.match(r"([ \t]+)\S", line) for line in old[1:]) if m]
    indent = indents[0] if indents else "  "
    for line in old[1:]:
        m = re.match(r"([ \t]+)(solved|arrival|tolerance)[ \t]*:", line)
        if m and m.group(1) == indent and _comment(line):
            notes[m.group(2)] = _comment(line)
    return notes, indent


def _wanted_expect(result: ScenarioResult) -> dict:
    arrival = {name: round(t, 2) for name, t in result.arrival.items() if t is not None}
    tolerance = result.tolerance if result.tolerance is not None else DEFAULT_TOLERANCE
    return {"solved": bool(result.solved), "arrival": arrival, "tolerance": float(tolerance)}


def _update_file(result: ScenarioResult, echo: Callable[[str], None]) -> str:
    """Rewrite one file's expect block; returns ``"updated"``, ``"same"`` or ``"error"``."""
    path = Path(result.path)
    shown = _display(result.file)
    wanted = _wanted_expect(result)
    if result.expected == wanted:
        return "same"
    data = _read_unchanged(path, result.sha256, shown, echo)
    if data is None:
        return "error"
    text = data.decode("utf-8")
    new_text = _rewritten(text, path, wanted, shown, echo)
    if new_text is None:
        return "error"
    diff = difflib.unified_diff(
        text.splitlines(keepends=True), new_text.splitlines(keepends=True),
        fromfile=f"a/{shown}", tofile=f"b/{shown}",
    )
    for line in diff:
        echo(line.rstrip("\r\n"))
    return _write_read_back(path, data, new_text, wanted, shown, echo)


def _read_unchanged(path: Path, sha256: str | None, shown: str, echo) -> bytes | None:
    """The file's bytes, if they are still the ones that were planned (None, said why, otherwise)."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        echo(f"update {shown}: cannot read the file ({exc.strerror or exc}); not updated")
        return None
    if hashlib.sha256(data).hexdigest() != sha256:
        echo(f"update {shown}: the file changed during the check; not updated")
        return None
    return data


def _rewritten(text: str, path: Path, wanted: dict, shown: str, echo) -> str | None:
    """The text with the wanted expect block, if it loads and reads back (None, said why, otherwise)."""
    try:
        new_text = rewrite_expect(text, wanted["solved"], wanted["arrival"], wanted["tolerance"])
    except (ValueError, yaml.YAMLError) as exc:
        echo(f"update {shown}: {_one_line(exc)}; not updated")
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # the check's row has shown the loading warnings
            ok = _round_trips(parse_scenario(new_text, str(path), base_dir=Path(path).parent), wanted)
    except ScenarioError as exc:
        echo(f"update {shown}: the rewritten file would not load ({'; '.join(str(exc).splitlines())}); not updated")
        return None
    if not ok:
        echo(f"update {shown}: the rewritten expect block does not read back; not updated")
        return None
    return new_text


def _write_read_back(path: Path, data: bytes, new_text: str, wanted: dict, shown: str, echo) -> str:
    """Write the new text; if the file then does not read back, restore ``data``."""
    new_data = new_text.encode("utf-8")
    write_bytes_atomic(path, new_data)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # as in _rewritten
            ok = _round_trips(load_scenario(path), wanted)
    except ScenarioError:
        ok = False
    if not ok:
        write_bytes_atomic(path, data)
        echo(f"update {shown}: the rewritten file did not read back; restored")
        return "error"
    return "updated"


def _round_trips(sc, wanted: dict) -> bool:
    """Whether a loaded scenario's expect block is the wanted one."""
    e = sc.expect
    return e is not None and {"solved": e.solved, "arrival": dict(e.arrival), "tolerance": e.tolerance} == wanted


def _update_files(results: list[ScenarioResult], echo: Callable[[str], None]) -> None:
    """``--update``: rewrite the expect block of each loaded file whose plan validates; print the counts."""
    counts = {"updated": 0, "same": 0, "error": 0}
    for r in results:
        if r.loaded and r.validator_ok and r.kind != "crash":
            counts[_update_file(r, echo)] += 1
    skipped = sum(not (r.loaded and r.validator_ok and r.kind != "crash") for r in results)
    echo(f"update: {counts['updated']} rewritten, {counts['same']} unchanged, "
         f"{skipped + counts['error']} not updated")
