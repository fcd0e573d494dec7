"""Vehicle kinds, one package each (usv, quadrotor)."""
