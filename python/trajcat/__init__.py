"""trajcat from Python.

Today this package holds the policy-server client (``trajcat.serve``); its modules generated
from ``proto/trajcat/serve/v1/policy.proto`` live in the build tree (``build/python``), where
the build copies this package too. Put ``build/python`` on ``sys.path`` (or ``PYTHONPATH``).
"""
