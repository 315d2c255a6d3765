"""The user guide's tables of variables and parameters against the packaged FMU (issue 29: the
parameter table said solver starts at 1 with three values, and gave phiMax no limit).

The judge is the FMU itself: its modelDescription.xml read with ElementTree (not fmpy, not
the package), and, for the limits the XML cannot state (M > 0 is a check of the FMU, not a
declared min), the FMU's own answer when a value at the limit is offered to it.  Every
variable and parameter of the XML must have its row, with its causality, variability,
initial, start, unit, display unit, declared min, and an enumeration's items and start; no
row may name what the FMU does not have.  docs/solvers.md's "the default" must name the
solver the FMU starts with.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
import zipfile

import pytest

from pendulum_fmu import paths

GUIDE = paths.REPO / "docs" / "user-guide.md"
SOLVERS = paths.REPO / "docs" / "solvers.md"


@pytest.fixture(scope="module")
def xml(fmu_file):
    with zipfile.ZipFile(fmu_file) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


def variables(root) -> dict[str, dict]:
    """{name: attributes of ScalarVariable and of its type element, type (Real, ...)}."""
    out = {}
    for sv in root.iter("ScalarVariable"):
        (typ,) = [c for c in sv if c.tag in ("Real", "Integer", "Boolean", "String", "Enumeration")]
        out[sv.get("name")] = {**sv.attrib, **typ.attrib, "type": typ.tag}
    return out


def enumeration(root, name: str) -> dict[int, str]:
    for t in root.iter("SimpleType"):
        if t.get("name") == name:
            return {int(i.get("value")): i.get("name") for i in t.iter("Item")}
    raise KeyError(name)


def table(page, heading: str) -> list[dict]:
    """The first markdown table after the heading, as {column: cell} rows (backticks
    kept)."""
    text = page.read_text()
    start = text.index(f"\n## {heading}\n")
    lines = text[start:].splitlines()[2:]
    rows = [line for line in lines[next(i for i, x in enumerate(lines) if x.startswith("|")) :]]
    rows = rows[: next((i for i, x in enumerate(rows) if not x.startswith("|")), len(rows))]
    cells = [[c.strip() for c in r.strip("|").split("|")] for r in rows]
    head, _, *body = cells
    return [dict(zip(head, r)) for r in body]


def names(cell: str) -> list[str]:
    return re.findall(r"`([^`]+)`", cell)


def number(text: str) -> float | None:
    text = text.strip()
    if text == "":
        return None
    return math.pi if text == "pi" else float(text)


def unit_of(cell: str) -> tuple[str | None, str | None]:
    """'rad (display deg)' -> ('rad', 'deg')."""
    m = re.fullmatch(r"\s*([^\s(]*)\s*(?:\(display ([^)]+)\))?\s*", cell)
    assert m, cell
    return (m.group(1) or None), m.group(2)


def _rows_by_name(rows, column="name"):
    out = {}
    for r in rows:
        group = names(r[column])
        for i, n in enumerate(group):
            out[n] = (r, i, len(group))
    return out


def test_every_variable_has_its_row(xml):
    declared = {n: v for n, v in variables(xml).items() if v.get("causality") != "parameter"}
    rows = _rows_by_name(table(GUIDE, "Variables"))
    assert sorted(rows) == sorted(declared), "rows and the model description's variables differ"
    for name, (row, i, n) in rows.items():
        v = declared[name]
        assert row["causality"] == v.get("causality", "local"), name
        variability, *initial = [s.strip() for s in row["variability / initial"].split(",")]
        assert variability == v.get("variability", "continuous"), name
        assert initial == ([v["initial"]] if "initial" in v else []), name
        start = number(row["start"])
        if "start" in v:
            assert start is not None and math.isclose(start, float(v["start"])), name
        else:
            assert start is None, name
        units = [u.strip() for u in row["unit"].split(",")]
        unit, display = unit_of(units[i] if len(units) == n else units[0])
        assert (unit, display) == (v.get("unit"), v.get("displayUnit")), name


def test_every_parameter_has_its_row(xml):
    declared = {n: v for n, v in variables(xml).items() if v.get("causality") == "parameter"}
    rows = _rows_by_name(table(GUIDE, "Parameters and their limits"))
    assert sorted(rows) == sorted(declared)
    for name, (row, _, _) in rows.items():
        v = declared[name]
        if v["type"] == "Enumeration":
            items = enumeration(xml, v["declaredType"])
            assert row["start"] == f"{v['start']} ({items[int(v['start'])]})", name
            assert f"enumeration `{v['declaredType']}`" in row["limits"], name
            listed = dict(re.findall(r"(\d+) = (\w+)", row["meaning"]))
            assert {int(k): n for k, n in listed.items()} == items, name
            continue
        assert math.isclose(number(row["start"]), float(v["start"])), name
        assert unit_of(row["unit"]) == (v.get("unit"), v.get("displayUnit")), name
        if "min" in v:  # a declared min: the row says it (> when the FMU refuses it too)
            assert re.fullmatch(rf">=? {float(v['min']):g}", row["limits"]), name
        if "max" in v:
            assert f"<= {float(v['max']):g}" in row["limits"], name


LIMITS = [("M", "> 0"), ("m", ">= 0"), ("l", "> 0"), ("I", ">= 0"), ("fixedStep", "> 0")]
LIMITS += [("phiMax", ">= 0")]


@pytest.mark.parametrize("name, limit", LIMITS)
def test_a_limit_in_the_table_is_the_fmus(fmu_file, name, limit):
    """The FMU itself accepts the bound of '>= 0' and refuses what is below; refuses the
    bound of '> 0' and accepts what is just above."""
    from pendulum_fmu.admission import refusal

    row = _rows_by_name(table(GUIDE, "Parameters and their limits"))[name][0]
    assert row["limits"] == limit
    accepted = [1e-9] + ([0.0] if limit == ">= 0" else [])
    refused = [-1e-9] + ([0.0] if limit == "> 0" else [])
    for value in accepted:
        assert refusal(fmu_file, {name: value}) is None, (name, value)
    for value in refused:
        assert refusal(fmu_file, {name: value}) is not None, (name, value)


def test_solvers_page_names_the_default(xml):
    v = variables(xml)["solver"]
    items = enumeration(xml, v["declaredType"])
    default = items[int(v["start"])]
    text = SOLVERS.read_text()
    said = re.findall(r"The default, \*\*(\w+)\*\*", text)
    said += [items[int(k)] for k in re.findall(r"`solver = (\d)`, the default", text)]
    assert said and set(said) == {default}, said
    for value, name in items.items():
        assert f"**{name}** (`solver = {value}`" in text, name
