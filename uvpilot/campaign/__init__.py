"""Monte-Carlo fault campaigns (``uvpilot campaign``): many cases of one base mission, each an in-process
lockstep run, summarised per control law.

- :mod:`uvpilot.campaign.spec`: the read campaign (its axes) and one case;
- :mod:`uvpilot.campaign.cases`: the axes expanded into the deterministic ordered list of cases;
- :mod:`uvpilot.campaign.metrics`: what one run is scored on, read as it flies;
- :mod:`uvpilot.campaign.run_case`: one case flown into one result row (an error row when it raises);
- :mod:`uvpilot.campaign.execute`: the cases on local processes or a Dask cluster, journalled to resume;
- :mod:`uvpilot.campaign.summary`, :mod:`uvpilot.campaign.tables`, :mod:`uvpilot.campaign.plots`: the
  per-law table, the Parquet/CSV files and the PNG figures.

The spec file is read by :mod:`uvpilot.loading.campaign` (the only layer that reads files).
"""
