"""The wheel's build hook: the repository's `worlds/` go into a wheel as `sim2d/_worlds`.

An editable install reads them where they are (`sim2d.world.loading.worlds_dir`), so only a
standard wheel gets the copy (copied into an editable install, the folder would shadow the
package).
"""

from hatchling.builders.hooks.plugin.interface import BuildHookInterface


class WorldsHook(BuildHookInterface):
    """Force-includes `worlds/*.toml` as package data of a standard wheel."""

    def initialize(self, version: str, build_data: dict) -> None:
        """Add the shipped worlds to a standard wheel's files."""
        if version == "standard":
            build_data["force_include"]["worlds"] = "sim2d/_worlds"
