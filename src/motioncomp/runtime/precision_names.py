"""The network precision names, torch-free so the CLI can offer them before it imports torch.

:data:`PRECISIONS` are the concrete ones every sampler takes (``precision=``; the first is the
library's default); :data:`PRECISION_CHOICES` adds ``auto``, which
:func:`motioncomp.runtime.precision.resolve_precision` turns into one of them for the machine.
"""

PRECISIONS = ("fp32", "bf16")
PRECISION_CHOICES = ("auto", *PRECISIONS)
