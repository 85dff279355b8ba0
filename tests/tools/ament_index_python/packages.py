"""get_package_share_directory as ament_index_python's, over AMENT_PREFIX_PATH."""
import os


class PackageNotFoundError(KeyError):
    pass


def get_package_share_directory(package_name):
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        share = os.path.join(prefix, "share", package_name)
        if prefix and os.path.isfile(os.path.join(share, "package.xml")):
            return share
    raise PackageNotFoundError(
        "package '%s' not found under AMENT_PREFIX_PATH" % package_name)
