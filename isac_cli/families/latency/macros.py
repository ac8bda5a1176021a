"""Macro family of the live plane's per-stage latency (campaign_numbers.tex: ``CAMPlat*``)."""

from ...plugins import macro_family

macro_family("CAMPlat", "latency", "_pooled", doc="per-stage latency over the pooled per-CPI samples of every run")
