"""``python -m opcua_skills``: the same as the ``opcua-skills`` command."""

from .cli import main

raise SystemExit(main())
