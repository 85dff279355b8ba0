"""The one function of ROS 2's ament_index_python that xacro's $(find PKG)
calls, for the tests' vendored packages (not on PyPI; ROS installs it).

A package's share folder is PREFIX/share/PKG for the first PREFIX of
AMENT_PREFIX_PATH (colon-separated) that has it, as in a ROS 2 install.
"""
from .packages import PackageNotFoundError, get_package_share_directory

__all__ = ["PackageNotFoundError", "get_package_share_directory"]
