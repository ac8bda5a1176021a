"""Entry point of one live process: ``python -m isac_cli.live.node ROLE SPEC_JSON``.

ROLE is ``ric``, ``gnb``, ``xapp`` or ``dashboard``; SPEC_JSON is a :class:`~.proc.Spec`. The
exit status is 0 for a clean end (including SIGTERM), 1 after a one-line error on stderr.
"""

from __future__ import annotations

import signal
import sys

ROLES = ("ric", "gnb", "xapp", "dashboard")


def main(argv: list[str] | None = None) -> int:
    # Ctrl-C is the launcher's (it stops every process with SIGTERM): ignored from the first
    # line, so a terminal's SIGINT to the group cannot break a child in its imports
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2 or argv[0] not in ROLES:
        print(f"usage: python -m isac_cli.live.node {{{','.join(ROLES)}}} SPEC_JSON", file=sys.stderr)
        return 2
    from .proc import Spec

    spec = Spec.from_json(argv[1])
    if argv[0] == "ric":
        from .ric import main as run
    elif argv[0] == "gnb":
        from .gnb import main as run
    elif argv[0] == "xapp":
        from .xapp import main as run
    else:
        from .dashboard import serve_main as run
    return run(spec)


if __name__ == "__main__":
    sys.exit(main())
