"""A mkdocs hook: `docs/worlds.md` gets the world-file reference generated from the schema."""

from sim2d.world.reference import reference

MARKER = "<!-- the reference, generated from sim2d.world.schema -->"


def on_page_markdown(markdown, page, config, files):
    """Put the generated reference where the marker stands."""
    return markdown.replace(MARKER, reference()) if MARKER in markdown else markdown
