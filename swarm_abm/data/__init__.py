"""Example data shipped with swarm-abm: the study's calibration runs in ARGoS (see README.md)."""
