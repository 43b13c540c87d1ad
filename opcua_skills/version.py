"""The package's version, apart from the package's face (``opcua_skills/__init__.py`` imports the
whole API; a server reading its BuildInfo must not)."""

__version__ = "0.1.0"
