"""Studies beyond the built-in families: the planar-array and multistatic altitude appendices.

Importing this package registers their metric families (:mod:`isac_cli.metrics.registry`),
macro families (:mod:`isac_cli.report.macros`) and figures (:mod:`isac_cli.report.figures`);
the three registries import it at their end.
"""

from . import altitude, multistatic, upa  # noqa: F401
