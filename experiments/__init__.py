"""Experiment files shipped with swarm-abm (``swarm-abm sweep --experiment NAME``)."""
