"""motioncomp: learn robot motions with diffusion policies and compose them."""

from importlib import metadata

try:
    __version__ = metadata.version("motioncomp")
except metadata.PackageNotFoundError:  # running from a source tree without install
    __version__ = "0.0.0"
