"""The de_dust2 world model shared by the simulator, the agents and the viewer, and the tools
that build, check and draw it."""

from ._asset import NavData, load_nav
from ._build import ASSET_DIR, build_asset_files, check_asset, download_sdist, write_asset
from ._cache import cache_dir
from ._errors import MapError
from ._map import EYE_HEIGHT, SITES, Map, load_map
from ._reference import compare_pvs, read_area_vis
from ._render import render_map
from ._sight import SightConfig

__all__ = [
    "ASSET_DIR",
    "EYE_HEIGHT",
    "SITES",
    "Map",
    "MapError",
    "NavData",
    "SightConfig",
    "build_asset_files",
    "cache_dir",
    "check_asset",
    "compare_pvs",
    "download_sdist",
    "load_map",
    "load_nav",
    "read_area_vis",
    "render_map",
    "write_asset",
]
