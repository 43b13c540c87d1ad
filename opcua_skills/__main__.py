"""``python -m opcua_skills``: the same as the ``opcua-skills`` command."""

from .cli import main

if __name__ == "__main__":  # a spawned worker (the dashboard's picture) imports this module again
    raise SystemExit(main())
