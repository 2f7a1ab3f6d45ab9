"""Operator experiments (thesis ch. 5-7): protocol, virtual sanding station, sessions, storage,
scripted participants, analysis and report.

Imports :mod:`teleosand.control` and :mod:`teleosand.sim`; nothing of the browser adapter
(:mod:`teleosand.virtual`) or the CLI, so that a session runs the same with a page, with a
scripted participant, or in a test.
"""
