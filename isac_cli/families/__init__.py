"""The campaign families, one package each: metric functions, studies, pooled metrics, macro
families, figures and claims of one group of campaigns, registered with the decorators of
:mod:`isac_cli.plugins`. Each announces itself by an entry point of the group ``isac.families``
(pyproject.toml), exactly as a family installed from another distribution does; nothing outside
its package names it."""
