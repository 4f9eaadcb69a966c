"""``python -m daf.cli``: the ``daf`` command."""

from daf.cli import main

raise SystemExit(main())
