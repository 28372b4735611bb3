"""Where the package's data lives: the source checkout (editable install) or a colcon/ament share directory."""

from __future__ import annotations

from pathlib import Path

_SOURCE_ROOT = Path(__file__).resolve().parent.parent


def config_dir() -> Path:
    """`config/` of the checkout when running from source, else `<share>/vistamp_ros/config`."""
    local = _SOURCE_ROOT / "config"
    if local.is_dir():
        return local
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("vistamp_ros")) / "config"
    except Exception as exc:  # pragma: no cover - only on broken installs
        raise FileNotFoundError(f"cannot find vistamp_ros config directory (looked in {local}): {exc}") from exc


def source_root() -> Path:
    return _SOURCE_ROOT
