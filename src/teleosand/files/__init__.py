"""Every file and parameter format people write, read at this edge into SI objects.

:mod:`.reader` is the one typed reader of them all (TOML tables and ROS parameter namespaces:
quantities with their units, unknown keys refused, fields named in errors); :mod:`.units`
parses quantities with units; :mod:`.part` the part tables that scenarios, protocols and the
ROS ``~part`` file share; :mod:`.presets` the built-in sanders; :mod:`.scenario` simulation
scenarios (the Table 4.1 cells ship in ``scenarios/``); :mod:`.controller` the teleoperation
controller's configuration, from a file or from ROS parameters; :mod:`.wear` the ``[wear]``
table of a sheet that dulls, which both read; :mod:`.measurement` the removal measured on a
coupon (centreline files, and the difference of two scans); :mod:`.excess` excess maps as
files, and the controller configuration's ``[surface]`` table that names one.
"""
