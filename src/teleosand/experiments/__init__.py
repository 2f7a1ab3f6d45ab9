"""Operator experiments (thesis ch. 5-7): protocol, sessions, storage, scripted participants,
analysis and report.

A session runs each trial on the virtual sanding station (:mod:`teleosand.teleop.station`, the
teleoperation loop with an ideal plant) and stores the loop's log. Imports
:mod:`teleosand.teleop` and :mod:`teleosand.sim`; nothing of the browser adapter
(:mod:`teleosand.virtual`, which shapes what a page is sent) or the CLI, so that a session runs
the same with a page, with a scripted participant, or in a test.
"""
