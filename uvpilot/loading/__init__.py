"""The one layer that reads files: missions, fleets, service configurations (and, through them, the catalogue).

Nothing below it imports it; it finds a vehicle kind by its ``vehicle:`` name and hands the
kind's own part of the schema to that kind. Its modules are imported by name
(``uvpilot.loading.missions``), so that importing one never drags in the others.
"""
