"""The bundled problem, body (``bodies/``) and scenario-family (``families/``) files.

Installed as the package ``planmpc.problems`` from ``problems/`` at the repository's top level;
``planmpc problems`` lists them and the loader finds them by name.
"""
