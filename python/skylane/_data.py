"""The files the wheel carries as package data, found through ``importlib.resources``.

``skylane/data/aerial-highway/`` is the bundled default scenario (``scenario.toml``, its
``.sumocfg`` and network; its ``[demand]`` section holds the demand generator's settings)
and ``skylane/data/prompts/`` the LLM agents' prompt templates. In a checkout both are
links to ``sumo-scenarios/aerial-highway/`` and ``agents/prompts/``; python/pyproject.toml's
``include`` puts the files they point to into the wheel (maturin's package walk does not
follow links), so an installed skylane needs no checkout.
"""

from __future__ import annotations

import pathlib
from importlib import resources

#: The default scenario's folder inside ``skylane/data``.
SCENARIO = "aerial-highway"
#: The prompt templates' folder inside ``skylane/data``.
PROMPTS = "prompts"


def data_dir(name: str) -> pathlib.Path:
    """The package-data folder ``skylane/data/<name>`` as a path, or an error saying that
    this install of skylane lacks it (a wheel built without its data)."""
    resource = resources.files("skylane") / "data" / name
    path = pathlib.Path(str(resource))
    if not path.is_dir():
        raise FileNotFoundError(
            f"skylane's package data '{name}' is missing ({path} is not a folder): this "
            "install was built without it; reinstall the wheel that scripts/setup-python.sh builds"
        )
    return path


def bundled_scenario() -> pathlib.Path:
    """The bundled aerial-highway scenario's folder (package data)."""
    return data_dir(SCENARIO)


def bundled_prompts() -> pathlib.Path:
    """The bundled prompt templates' folder (package data)."""
    return data_dir(PROMPTS)
