"""mkdocs hooks: generated pages, so the site cannot drift from the code.

- `docs/worlds.md` gets the world-file reference generated from the schema;
- `docs/examples.md` gets every script of the repository's `examples/` ladder,
  its first docstring line as the heading and its code.
"""

import ast
from pathlib import Path

from sim2d.world.reference import reference

WORLDS = "<!-- the reference, generated from sim2d.world.schema -->"
EXAMPLES = "<!-- the examples, generated from examples/ -->"
LADDER = Path(__file__).resolve().parent.parent / "examples"


def examples() -> str:
    """Each example of the ladder: a heading from its docstring, and its code."""
    parts = []
    for path in sorted(LADDER.glob("[0-9][0-9]_*.py")):
        code = path.read_text(encoding="utf-8")
        title = ast.get_docstring(ast.parse(code)).splitlines()[0]
        parts.append(f"## {title}\n\n`examples/{path.name}`\n\n```python\n{code.rstrip()}\n```")
    return "\n\n".join(parts) + "\n"


def on_page_markdown(markdown, page, config, files):
    """Put the generated text where a marker stands."""
    if WORLDS in markdown:
        return markdown.replace(WORLDS, reference())
    if EXAMPLES in markdown:
        return markdown.replace(EXAMPLES, examples())
    return markdown
