"""The reference pages cannot drift from the code: docs/parameters.md lists every field of
glsph.Params with its default as Params() has it, and docs/cli.md names every command and every
flag of the argument parser. Mutations caught: a Params field added, renamed or given another
default; a flag added to a command's parser; a page row or section deleted."""
import argparse
import dataclasses
import re
import tomllib

from docs_markdown import ROOT, blocks

from glsph.cli import build_parser
from glsph.model.params import Params


def parameter_rows() -> dict:
    """{field: default cell} of the table in docs/parameters.md whose first column is `field`."""
    rows = {}
    for block in blocks((ROOT / "docs" / "parameters.md").read_text()):
        if block.kind == "table" and block.lines[0].replace(" ", "").startswith("|field|default|"):
            for line in block.lines[2:]:
                cells = [c.strip() for c in line.strip().strip("|").split("|")]
                name = cells[0].strip("`")
                assert name not in rows, f"docs/parameters.md lists {name} twice"
                rows[name] = cells[1]
    return rows


def toml_value(cell: str):
    assert cell.startswith("`") and cell.endswith("`"), f"a default is written as `TOML`, got {cell!r}"
    return tomllib.loads(f"v = {cell.strip('`')}")["v"]


def test_parameters_page_lists_every_field_with_its_default():
    rows = parameter_rows()
    fields = {f.name for f in dataclasses.fields(Params)}
    assert set(rows) == fields, (f"docs/parameters.md: missing {sorted(fields - set(rows))}, "
                                 f"not fields of Params {sorted(set(rows) - fields)}")
    defaults = Params()
    wrong = []
    for name, cell in rows.items():
        actual = getattr(defaults, name)
        written = toml_value(cell)
        same = list(actual) == written if isinstance(actual, tuple) else \
            (type(written) is type(actual) or {type(written), type(actual)} <= {int, float}) and written == actual
        if not same:
            wrong.append(f"{name}: the page says {cell}, Params() has {actual!r}")
    assert not wrong, "docs/parameters.md defaults differ from glsph.Params():\n" + "\n".join(wrong)


def commands() -> dict:
    """{verb: its argparse parser} of the glsph command."""
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def cli_sections() -> dict:
    """{verb: the text of its section} of docs/cli.md (sections headed ## `glsph VERB`)."""
    text = (ROOT / "docs" / "cli.md").read_text()
    parts = re.split(r"^## `glsph (\w+)[^`]*`\s*$", text, flags=re.M)
    return dict(zip(parts[1::2], parts[2::2]))


def test_cli_page_has_every_command_and_flag():
    sections = cli_sections()
    verbs = commands()
    assert set(sections) == set(verbs), (f"docs/cli.md: sections missing for {sorted(set(verbs) - set(sections))}, "
                                         f"sections of no command {sorted(set(sections) - set(verbs))}")
    missing = []
    for verb, parser in verbs.items():
        for action in parser._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            names = action.option_strings or [action.metavar or action.dest]
            for name in names:
                if not re.search(rf"`{re.escape(name)}[ =`\[]", sections[verb]):
                    missing.append(f"glsph {verb} {name}")
    assert not missing, "docs/cli.md does not document (as `FLAG ...`):\n" + "\n".join(missing)
