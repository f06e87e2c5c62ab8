"""The host software's version, from the installed distribution."""
from importlib.metadata import PackageNotFoundError, version

try:
    SOFTWARE_VERSION = version("thermal-comfort-manikin")
except PackageNotFoundError:  # running from a source tree that was never installed
    SOFTWARE_VERSION = "0+unknown"
