"""isac: UL-SRS bistatic ISAC reproduction pipeline (channel -> gNB sensing -> xApp tracker)."""

__version__ = "0.1.0"
