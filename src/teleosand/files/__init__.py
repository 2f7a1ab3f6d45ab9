"""Every file and parameter format people write, read at this edge into SI objects.

:mod:`.units` parses quantities with units; :mod:`.presets` the built-in sanders; :mod:`.scenario`
simulation scenarios (the Table 4.1 cells ship in ``scenarios/``); :mod:`.controller` the
teleoperation controller's configuration.
"""
