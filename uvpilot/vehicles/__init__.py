"""Vehicle kinds as plug-ins: one folder per kind, behind :class:`uvpilot.vehicles.kind.VehicleKind`."""
