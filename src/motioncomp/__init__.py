"""motioncomp: learn robot motions with diffusion policies and compose them."""

from importlib import metadata

from motioncomp.runtime.errors import MotioncompError

try:
    __version__ = metadata.version("motioncomp")
except metadata.PackageNotFoundError:  # running from a source tree without install
    __version__ = "0.0.0"

__all__ = ["MotioncompError", "__version__"]
