"""The de_dust2 world model shared by the simulator, the agents and the viewer."""

from ._asset import NavData, load_nav
from ._errors import MapError
from ._map import EYE_HEIGHT, SITES, Map, load_map
from ._sight import SightConfig

__all__ = [
    "EYE_HEIGHT",
    "SITES",
    "Map",
    "MapError",
    "NavData",
    "SightConfig",
    "load_map",
    "load_nav",
]
