"""The live sensing plane (``isac live``): the batch stages as real processes on loopback sockets.

gNB process (channel + sensing CPI by CPI, the batch stage's code; its E2 agent) -> E2AP over
length-prefixed TCP (:mod:`.framing`; no SCTP on this host) -> RIC relay process -> xApp process
(the batch tracker, :class:`isac_cli.tracking.xapp.Tracker`) -> track store (SQLite in the run
directory, or Redis) -> dashboard (FastAPI, polling a JSON state endpoint).

Modules: :mod:`.e2ap` (O-RAN E2AP through pycrate's compiled module), :mod:`.e2sm` (E2SM-SENS: plain SM-SENS
report or ASN.1 ``e2sm_sens.asn``), :mod:`.framing`; the processes :mod:`.gnb`, :mod:`.ric`,
:mod:`.xapp`, their launcher :mod:`.supervisor`; :mod:`.store`, :mod:`.dashboard`, and the
``latency`` metric family (:mod:`.metrics`). Needs the ``live`` extra.
"""
