"""Freight wagon on three-piece bogies (issue 7): layout, parameters, tables, kernel, solver.

``FreightSimulation`` (simulator.py) is the entry point; ``layout.py`` names the 59 DOF.
"""
