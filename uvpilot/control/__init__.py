"""Control laws: heading and speed tracking now; LMI synthesis, QP compensation and FTC laws later."""
