"""Import open3d after loading ``libusb-1.0`` from the ``libusb-package`` wheel.

open3d's wheel links ``libusb-1.0.so.0``, which a fresh machine may lack; ``libusb-package``
ships it. Loading it with ``RTLD_GLOBAL`` first lets ``import open3d`` resolve it, so the
project works through ``uv run`` without a system package. Use ``from
usdrake.perception._open3d import o3d``.
"""

from __future__ import annotations

import ctypes

import libusb_package

ctypes.CDLL(str(libusb_package.get_library_path()), mode=ctypes.RTLD_GLOBAL)

import open3d as o3d  # noqa: E402

o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)

__all__ = ["o3d"]
