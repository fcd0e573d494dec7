"""The unmanned surface vessel kind; its shipped vessel files are in vessels/ and the LPV table in lpv/."""
