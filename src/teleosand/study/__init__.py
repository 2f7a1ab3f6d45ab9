"""Studies on the simulator for the process engineer: measurements, calibration, cycle time,
sweeps, sandpaper wear.

One module a task, each above :mod:`teleosand.sim` and :mod:`teleosand.files`:

- :mod:`.measure`: a measured coupon beside the simulation of the same run;
- :mod:`.calibrate`: the Preston coefficient (and pad modulus) fitted to measured coupons;
- :mod:`.cycletime`: the fastest settings that sand a part to a depth within a tolerance;
- :mod:`.dwell`: the offline dwell-time bound, a constant-force raster planned from an
  excess map by non-negative least squares, and its check through the simulator;
- :mod:`.excess`: the excess map of a scan table over its nominal part, the dwell-time bound
  on it planned and simulated, what a run left of it, and demo files to try them on;
- :mod:`.surface`: the acceptance study of sanding to the surface, scripted participants'
  trials beside the dwell-time bound on the same excess map: residual excess, over-sanded
  area and time per method, as a table and figures;
- :mod:`.rescan`: a re-scan mid-session against the drift of a wrong Preston coefficient in
  the controller's to-surface mode, the whole loop simulated;
- :mod:`.sweep`: a parameter study of a scenario on a Dask cluster, into Parquet;
- :mod:`.wear`: sandpaper wear fitted from coupons on one sheet, and a long depth-control
  session on a dulling sheet with and without the controller's compensation.

The modules import nothing from each other's packages' internals; import the one you need
(``from teleosand.study import sweep``).
"""
